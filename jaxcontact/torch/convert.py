"""Weights both ways between the Flax models (f_δ, the manifold, the style-transfer generator, the style
classifier) and their torch twins; the paper's window-level transfer in torch; self-contained exports (f_δ,
the manifold's decoder).

The mapping is mechanical, leaf by leaf: Dense kernels ``(in, out)`` ↔ ``nn.Linear.weight`` ``(out, in)``;
Conv kernels ``(k, in, out)`` ↔ ``nn.Conv1d.weight`` ``(out, in, k)``; Flax's separate query / key / value
projections ``(W, heads, head_dim)`` ↔ rows ``[0:W]``, ``[W:2W]``, ``[2W:3W]`` of ``nn.MultiheadAttention``'s
fused ``in_proj_weight``, the output projection ``(heads, head_dim, W)`` ↔ ``out_proj.weight``; LayerNorm
``scale`` ↔ ``weight`` (ε = 1e-6 on both sides); the U-Net stack's ``in_i`` / ``middle`` / ``skip_i`` /
``out_i`` ↔ ``inputs.i`` / ``middle`` / ``skips.i`` / ``outputs.i``.
"""

from __future__ import annotations

import dataclasses
import re
from collections import OrderedDict

import jax
import numpy as np
import torch
from torch import nn

from ..classifier.model import StyleClassifier
from ..classifier.model import init_params as classifier_init
from ..fdelta.model import ContactModel
from ..fdelta.model import param_template as fdelta_template
from ..manifold.model import ManifoldModel
from ..manifold.model import param_template as manifold_template
from ..nn.classifier import ClassifierConfig
from ..nn.contact_net import ContactNetConfig
from ..nn.generator import GeneratorConfig
from ..nn.manifold import ManifoldConfig
from ..transfer.model import TransferModel
from ..transfer.model import param_template as generator_template
from .generator import Generator, Transfer
from .nets import ContactNet, Manifold, StyleNet

__all__ = ["flax_to_state_dict", "state_dict_to_flax", "to_torch", "from_torch", "FdeltaExport", "DecodeExport",
           "export_module", "export_example", "torchscript", "exported_program", "frame_range", "transfer_module"]

_RENAMES = ((r"^in_(\d+)$", r"inputs.\1"), (r"^out_(\d+)$", r"outputs.\1"), (r"^skip_(\d+)$", r"skips.\1"),
            (r"^block_(\d+)$", r"blocks.\1"), (r"^extra_(\d+)$", r"extra.\1"), (r"^res_(\d+)$", r"res.\1"))
_ATTN = ("query", "key", "value")


def _module_name(parts: list[str], in_stack: bool) -> str:
    out = []
    for p in parts:
        name = p
        if in_stack or p.startswith("res_"):
            for pat, rep in _RENAMES:
                if re.match(pat, p):
                    name = re.sub(pat, rep, p)
                    break
        out.append(name)
    return ".".join(out)


def _leaves(tree, prefix=()):
    for k, v in tree.items():
        if isinstance(v, dict):
            yield from _leaves(v, prefix + (k,))
        else:
            yield prefix + (k,), v


def _target(path: tuple[str, ...]):
    """A Flax leaf path → ``(torch name, kind, slot)``; ``slot`` picks q/k/v rows of a fused projection."""
    *mods, leaf = path
    in_stack = bool(mods) and mods[0] in ("encoder", "decoder")
    if len(mods) >= 2 and mods[-2] in ("self_attn", "cross_attn") and mods[-1] in _ATTN + ("out",):
        base = _module_name(mods[:-1], in_stack)
        if mods[-1] == "out":
            return f"{base}.out_proj.{'weight' if leaf == 'kernel' else 'bias'}", "attn_out_" + leaf, None
        return f"{base}.in_proj_{'weight' if leaf == 'kernel' else 'bias'}", "attn_in_" + leaf, _ATTN.index(mods[-1])
    base = _module_name(mods, in_stack)
    name = {"kernel": "weight", "scale": "weight", "bias": "bias"}.get(leaf)
    if name is None:  # a bare parameter (positional embedding, tokens, phases)
        return _module_name(mods + [leaf], in_stack), "param", None
    return f"{base}.{name}" if base else name, leaf, None


def flax_to_state_dict(params) -> "OrderedDict[str, torch.Tensor]":
    """Flax parameters of f_δ, the manifold, the generator or the style classifier → the twin's ``state_dict``
    (float32 or float64 as given)."""
    out: dict = {}
    fused: dict = {}
    for path, v in _leaves(params):
        a = np.asarray(v)
        name, kind, slot = _target(path)
        if kind == "kernel":  # Dense (in, out); Conv (k, in, out); the generator's temporal conv (k, 1, in, out)
            t = a.T if a.ndim == 2 else np.transpose(a[:, 0] if a.ndim == 4 else a, (2, 1, 0))
        elif kind == "attn_in_kernel":  # (W, H, D) → rows of (3W, W)
            t = a.reshape(a.shape[0], -1).T
        elif kind == "attn_in_bias":
            t = a.reshape(-1)
        elif kind == "attn_out_kernel":  # (H, D, W) → (W, H·D)
            t = a.reshape(-1, a.shape[-1]).T
        else:
            t = a
        if slot is None:
            out[name] = torch.from_numpy(np.array(t, order="C"))
        else:
            fused.setdefault(name, [None, None, None])[slot] = t
    for name, parts in fused.items():
        out[name] = torch.from_numpy(np.array(np.concatenate(parts, axis=0), order="C"))
    return OrderedDict(sorted(out.items()))


def state_dict_to_flax(state_dict, template) -> dict:
    """A twin's ``state_dict`` → Flax parameters shaped like ``template`` (arrays or ShapeDtypeStructs);
    a missing or mis-shaped tensor is an error naming it."""
    sd = {k: v.detach().cpu().numpy() if isinstance(v, torch.Tensor) else np.asarray(v) for k, v in state_dict.items()}
    used = set()

    def fill(tree, prefix=()):
        res = {}
        for k, v in tree.items():
            if isinstance(v, dict):
                res[k] = fill(v, prefix + (k,))
                continue
            name, kind, slot = _target(prefix + (k,))
            if name not in sd:
                raise KeyError(f"the state dict has no {name!r} (for the Flax parameter {'/'.join(prefix + (k,))})")
            used.add(name)
            t = sd[name]
            shape = tuple(v.shape)
            if slot is not None:
                W = t.shape[0] // 3
                t = t[slot * W : (slot + 1) * W]
            if kind == "kernel":
                a = t.T if len(shape) == 2 else np.transpose(t, (2, 1, 0))
                if len(shape) == 4 and a.ndim == 3:
                    a = a[:, None]
            elif kind == "attn_in_kernel":
                a = t.T.reshape(shape)
            elif kind in ("attn_in_bias", "attn_out_kernel"):
                a = (t.T if kind == "attn_out_kernel" else t).reshape(shape)
            else:
                a = t
            if tuple(a.shape) != shape:
                raise ValueError(f"{name}: shape {tuple(t.shape)} does not fit the Flax parameter "
                                 f"{'/'.join(prefix + (k,))} of shape {shape}")
            res[k] = np.asarray(a, dtype=np.dtype(v.dtype))
        return res

    params = fill(template)
    extra = sorted(set(sd) - used)
    if extra:
        raise KeyError(f"the state dict has tensors this model does not: {extra}")
    return params


def to_torch(model, dtype=torch.float32):
    """A bundled f_δ (:class:`~jaxcontact.fdelta.ContactModel`), manifold
    (:class:`~jaxcontact.manifold.ManifoldModel`), style-transfer generator
    (:class:`~jaxcontact.transfer.TransferModel`: its network alone, :class:`jaxcontact.torch.Generator`, on
    the model's graph levels) or style classifier (:class:`~jaxcontact.classifier.StyleClassifier`: its network,
    :class:`jaxcontact.torch.StyleNet`) → ``(module, state_dict)``, the module in eval mode with the weights
    loaded."""
    if isinstance(model, ContactModel):
        module = ContactNet(model.config)
    elif isinstance(model, ManifoldModel):
        module = Manifold(model.config, 12 * model.num_joints)
    elif isinstance(model, TransferModel):
        module = Generator(model.config, model.graph)
    elif isinstance(model, StyleClassifier):
        module = StyleNet(model.config, int(np.prod(np.shape(model.feature_mean))))
    else:
        raise TypeError("to_torch takes a ContactModel, a ManifoldModel, a TransferModel or a StyleClassifier, got "
                        f"{type(model).__name__}")
    sd = flax_to_state_dict(model.params)
    module.load_state_dict(sd)
    return module.to(dtype).eval(), OrderedDict((k, v.to(dtype)) for k, v in module.state_dict().items())


def from_torch(state_dict, config, like=None, **fields):
    """A twin's ``state_dict`` and its config (:class:`ContactNetConfig`, :class:`ManifoldConfig`,
    :class:`GeneratorConfig` or :class:`ClassifierConfig`) → the pytree model. The statistics and skeleton
    come from ``like`` (a model of the same kind, e.g. the one exported) or from ``fields`` (``hip_std`` for
    f_δ; ``feature_mean``, ``feature_std``, ``hip_std``, ``skeleton``, ``profile`` for the manifold); a
    generator needs ``like``, a :class:`~jaxcontact.transfer.TransferModel` whose manifold, f_δ, graph and
    encoder statistics it keeps, and a style classifier a :class:`~jaxcontact.classifier.StyleClassifier`
    whose statistics and labels it keeps."""
    if isinstance(config, ContactNetConfig):
        params = state_dict_to_flax(state_dict, fdelta_template(config))
        base = like if like is not None else ContactModel(config, None, fields.pop("hip_std"))
        return dataclasses.replace(base, config=config, params=params, **fields)
    if isinstance(config, ManifoldConfig):
        if like is None:
            like = ManifoldModel(config, None, fields.pop("feature_mean"), fields.pop("feature_std"),
                                 fields.pop("hip_std"), fields.pop("skeleton"), fields.pop("profile"))
        params = state_dict_to_flax(state_dict, manifold_template(config, like.num_joints))
        return dataclasses.replace(like, config=config, params=params, **fields)
    if isinstance(config, GeneratorConfig):
        if not isinstance(like, TransferModel):
            raise TypeError("from_torch of a generator needs like=, the TransferModel whose manifold, f_δ and graph "
                            f"it works with, got {type(like).__name__}")
        params = state_dict_to_flax(state_dict, generator_template(config, like.graph, like.manifold.num_joints, like.window))
        return dataclasses.replace(like, config=config, params=params, **fields)
    if isinstance(config, ClassifierConfig):
        if not isinstance(like, StyleClassifier):
            raise TypeError("from_torch of a style classifier needs like=, the StyleClassifier whose statistics and "
                            f"labels it keeps, got {type(like).__name__}")
        template = jax.eval_shape(lambda: classifier_init(config, *np.shape(like.feature_mean)[:1], like.window))
        return dataclasses.replace(like, config=config, params=state_dict_to_flax(state_dict, template), **fields)
    raise TypeError("from_torch takes a ContactNetConfig, a ManifoldConfig, a GeneratorConfig or a ClassifierConfig, "
                    f"got {type(config).__name__}")


class FdeltaExport(nn.Module):
    """Raw hip ``(B, T, 3)`` → the paper's contact probabilities ``(B, T, 2)`` (HardSigmoid, left first)."""

    def __init__(self, net: ContactNet, hip_std):
        super().__init__()
        self.net = net
        self.register_buffer("hip_std", torch.as_tensor(np.asarray(hip_std), dtype=torch.float32))

    def logits(self, hip):
        """Raw hip → f_δ's pre-activations ``(B, T, 2)``."""
        return self.net(hip / self.hip_std)

    def forward(self, hip):
        return torch.clamp(self.logits(hip) / 6.0 + 0.5, 0.0, 1.0)


class DecodeExport(nn.Module):
    """``(z, raw hip (B, T, 3))`` → raw features ``(B, T, 12·J)`` (the manifold's ``decode``)."""

    def __init__(self, net: Manifold, feature_mean, feature_std, hip_std):
        super().__init__()
        self.net = net
        self.register_buffer("feature_mean", torch.as_tensor(np.asarray(feature_mean).reshape(-1), dtype=torch.float32))
        self.register_buffer("feature_std", torch.as_tensor(np.asarray(feature_std).reshape(-1), dtype=torch.float32))
        self.register_buffer("hip_std", torch.as_tensor(np.asarray(hip_std), dtype=torch.float32))

    def forward(self, z, hip):
        return self.net.decode(z, hip / self.hip_std) * self.feature_std + self.feature_mean


def _check_exportable(model):
    if not isinstance(model, (ContactModel, ManifoldModel)):
        raise TypeError(f"the exports are of f_δ (a ContactModel) or the manifold's decoder (a ManifoldModel), got "
                        f"{type(model).__name__}")


def export_module(model):
    """The self-contained module for ``jaxcontact export-torch`` (normalisation inside), in eval mode: f_δ's
    probabilities or the manifold's decoder."""
    _check_exportable(model)
    module, _ = to_torch(model)
    if isinstance(model, ContactModel):
        return FdeltaExport(module, model.hip_std).eval()
    return DecodeExport(module, model.feature_mean, model.feature_std, model.hip_std).eval()


def export_example(model, frames: int = 64) -> tuple:
    """Zero inputs of one window of ``frames`` frames (a batch of 2) in the exported module's signature."""
    _check_exportable(model)
    if isinstance(model, ContactModel):
        return (torch.zeros(2, frames, 3),)
    return (torch.zeros((2,) + tuple(model.latent_shape(frames))), torch.zeros(2, frames, 3))


def torchscript(model, frames: int = 64):
    """:func:`export_module` traced to TorchScript (``torch.jit.save`` it; ``torch.jit.load`` reads it without
    this package). The trace holds for any batch size and any length: the networks have no branch on shapes."""
    import warnings

    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tracer's notes on shape checks, which hold for any length
        return torch.jit.trace(export_module(model), export_example(model, frames), check_trace=False)


def exported_program(model, frames: int = 64):
    """:func:`export_module` as a ``torch.export.ExportedProgram`` (``torch.export.save`` it to a ``.pt2``;
    ``torch.export.load(path).module()`` reads it without this package), the batch size and the number of
    frames left dynamic. torch.export finds their ranges from the network: f_δ needs at least 6 frames (its
    first convolution's reflected padding), the manifold at most its positional embedding's ``max_frames``;
    ``range_constraints`` of the program lists them. A frame-level latent shares the hip's frame count."""
    module, example = export_module(model), export_example(model, frames)  # both refuse another kind of model
    auto = torch.export.Dim.AUTO
    hip = {0: auto, 1: auto}
    if isinstance(model, ContactModel):
        shapes = (hip,)
    else:  # a frame-level z is (T, C); otherwise (tokens, width) whatever the length
        shapes = ({0: auto, 1: auto} if model.config.variant == "frame" else {0: auto}, hip)
    with torch.no_grad():
        return torch.export.export(module, example, dynamic_shapes=shapes)


def frame_range(program) -> tuple[int, int | None]:
    """The numbers of frames an :func:`exported_program` takes, as torch.export found them: ``(lowest,
    highest)``, ``None`` for no upper bound."""
    import sympy

    names = program.graph_signature.user_inputs
    hip = [n for n in program.graph.nodes if n.op == "placeholder" and n.name in names][-1].meta["val"]
    frames = hip.shape[1]
    if not isinstance(frames, torch.SymInt):
        return int(frames), int(frames)
    r = program.range_constraints[frames.node.expr]
    return int(r.lower), int(r.upper) if isinstance(r.upper, sympy.Integer) else None


def transfer_module(model: TransferModel, dtype=torch.float32) -> Transfer:
    """The whole window-level style transfer of a :class:`~jaxcontact.transfer.TransferModel` with the model's
    own dials, in torch (:class:`jaxcontact.torch.generator.Transfer`: the generator twin, the manifold twin's
    decoder, f_δ (:class:`FdeltaExport`) where the ``"timing"`` contact dial or the ``"gait"`` style dial reads the
    gait, and the statistics),
    in eval mode.
    ``model.with_dials("code", "code")`` gives the paper's rule."""
    if model.rules.content_detail or model.rules.style_limbs != "always":
        raise ValueError(f"the torch twin's transfer has no content detail and styles the limbs always; this model's "
                         f"rules add {model.rules.content_detail:g} of the detail and style the limbs "
                         f"{model.rules.style_limbs!r} (model.with_rules(rules.replace(content_detail=0, "
                         "style_limbs='always')) converts the rest)")
    generator, _ = to_torch(model, dtype)
    manifold, _ = to_torch(model.manifold, dtype)
    m = model.manifold
    stats = [np.asarray(a) for a in (m.feature_mean, m.feature_std, m.hip_std, model.encoder_mean, model.encoder_std)]
    reads_gait = model.rules.contact_dial == "timing" or model.rules.style_dial == "gait"
    fdelta = FdeltaExport(to_torch(model.fdelta, dtype)[0], model.fdelta.hip_std) if reads_gait else None
    return Transfer(generator, manifold, *stats, trajectory_dial=model.rules.trajectory_dial, contact_dial=model.rules.contact_dial,
                    slow_frames=model.rules.slow_frames, fdelta=fdelta, style_dial=model.rules.style_dial).to(dtype).eval()
