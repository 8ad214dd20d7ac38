"""The style-transfer model as a pytree, and the generator's operations as pure functions of it.

:class:`TransferModel` holds the generator's parameters and the normalisation of its graph encoders'
input (leaves), the frozen manifold and f_δ it decodes and is trained through (nested pytrees), and the
generator's configuration and skeleton graph (static). Functions here work on one or more windows of the
manifold's length in the manifold's *normalised* units (features ``(B, T, J, 12)`` as the manifold
normalises them, hip ``(B, T, 3)`` divided by its std), which is what training uses; whole clips in
physical units go through :mod:`jaxcontact.transfer.api`.

**Hiding the hip from the graph encoders** (:func:`hide_root`): the 12·J features are in the root frame
(the hip projected to the floor, turned to the facing direction), but every joint's velocity includes
the root's travel and turning, and every position carries the hip's height. The encoders therefore see

* positions relative to the hip joint (its height and its sway inside the root frame removed),
* velocities recomputed as the frame-to-frame change of those positions (motion relative to the moving
  root frame: no travel, no turning),
* the hip joint's own position and velocity (now zero), and every joint's orientation axes as they are
  (they are relative to the facing direction already).

Two motions that differ only in their root path (translation, a constant heading, the hip height) thus
give the same encoder input.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..core.bodyparts import body_graph
from ..core.profiles import get_profile
from ..core.pytree import Info, bundle
from ..fdelta import model as fdm
from ..core.rules import InferenceRules
from ..io.bundles import read_model, write_model
from ..manifold import model as mm
from ..nn.generator import Generator, GeneratorConfig
from ..nn.graph import GraphLevels, graph_levels
from ..nn.manifold import Manifold
from .hip_parts import hide_root

__all__ = ["TransferModel", "DEFAULT_TRANSFER", "TRAJECTORY_DIALS", "CONTACT_DIALS", "hide_root", "encoder_input", "style_codes", "contact_code",
           "trajectory_code", "generate", "decode_motion", "init_params", "param_template", "load",
           "skeleton_graph", "encoder_stats"]

DEFAULT_TRANSFER = Path(__file__).resolve().parents[1] / "data" / "models" / "transfer_bandai.msgpack"
from ..core.rules import CONTACT_DIALS, TRAJECTORY_DIALS  # noqa: E402  (one home for the dials)
from ..core.normalizer import Normalizer


def skeleton_graph(skeleton, profile: str) -> GraphLevels:
    """The generator's graph levels for a prepared skeleton under a profile."""
    return graph_levels(tuple(skeleton.parents), body_graph(skeleton, get_profile(profile)))


@bundle("params", "encoder_mean", "encoder_std", "manifold", "fdelta")
@dataclasses.dataclass(frozen=True)
class TransferModel:
    """A generator with the frozen manifold and f_δ it works through.

    Attributes:
        config: the generator's configuration (static).
        params: its parameters.
        encoder_mean, encoder_std: ``(J, 12)`` normalisation of the graph encoders' hip-hidden input.
        manifold: the frozen CVAE manifold (decoder D, encoder E for L_style).
        fdelta: the frozen contact network f_δ.
        graph: the skeleton's graph levels (static, derived from the manifold's skeleton and profile).
        info: metadata (model card; static).
        rules: the :class:`~jaxcontact.InferenceRules` it runs by (static; its file's): what the trajectory,
            contact and style weights interpolate (``trajectory_dial``, ``contact_dial``, ``style_dial``;
            ``"code"`` each, the paper's rule: its codes z_tj, z_ct, z_s; the departures ``"path"``,
            ``"anchored"``, ``"gait"``, ``"timing"`` are described in :mod:`jaxcontact.transfer.api`), the
            moving average's length ``slow_frames`` for the split dials, and the reconstruction of its outputs,
            which its ``manifold`` carries too (:meth:`with_rules` keeps the two the same).
    """

    config: GeneratorConfig
    params: dict | None
    encoder_mean: jax.Array | np.ndarray
    encoder_std: jax.Array | np.ndarray
    manifold: mm.ManifoldModel
    fdelta: fdm.ContactModel
    graph: GraphLevels
    info: Info = Info()
    rules: InferenceRules | None = None

    def __post_init__(self):
        if not isinstance(self.info, Info):
            object.__setattr__(self, "info", Info(self.info))
        if self.rules is None:  # the paper's dials, reconstructing as its manifold does
            object.__setattr__(self, "rules", InferenceRules(**self.manifold.rules.reconstruction()))
        if not isinstance(self.rules, InferenceRules):
            raise TypeError(f"rules must be an InferenceRules, got {type(self.rules).__name__}")
        if self.manifold.rules.reconstruction() != self.rules.reconstruction():  # one reconstruction: the rules'
            object.__setattr__(self, "manifold", self.manifold.with_rules(self.manifold.rules.replace(**self.rules.reconstruction())))

    @property
    def net(self) -> Generator:
        return Generator(self.config, self.graph)

    @property
    def window(self) -> int:
        return self.manifold.window

    def with_rules(self, rules: InferenceRules) -> "TransferModel":
        """This model running by ``rules``: its dials, and its outputs reconstructed by the rules (its manifold's
        rules carry the same reconstruction)."""
        if not isinstance(rules, InferenceRules):
            raise TypeError(f"rules must be an InferenceRules, got {type(rules).__name__}")
        return dataclasses.replace(self, rules=rules)

    def with_dials(self, trajectory: str | None = None, contact: str | None = None,
                   slow_frames: int | None = None, style: str | None = None) -> "TransferModel":
        """:meth:`with_rules` for the dials alone: its trajectory dial ``trajectory`` (``"code"``, ``"path"`` or
        ``"anchored"``), contact dial ``contact`` (``"code"``, ``"gait"`` or ``"timing"``), a ``slow_frames``-frame
        moving average and style dial ``style`` (``"code"`` or ``"gait"``); each None: its own."""
        return self.with_rules(self.rules.replace(trajectory_dial=trajectory, contact_dial=contact,
                                                  slow_frames=slow_frames, style_dial=style))

    @property
    def encoder_norm(self) -> Normalizer:
        """The graph encoders' input normalisation (``encoder_mean``, ``encoder_std``)."""
        return Normalizer(self.encoder_mean, self.encoder_std)

    @property
    def skeleton(self):
        return self.manifold.skeleton

    def save(self, path, manifold_file: str | None = None, fdelta_file: str | None = None) -> None:
        """``path`` (.msgpack: the generator's parameters) and ``path.json`` (its configuration, encoder
        statistics, model card). The manifold and f_δ it works through are either named (``manifold_file``,
        ``fdelta_file``: files in the same folder that already hold them, as the bundled models do) or
        written beside it as ``<stem>.manifold.msgpack`` and ``<stem>.fdelta.msgpack``. The file records its
        :attr:`rules` (dials and reconstruction), and :func:`load` gives it back running by them, whatever rules
        the manifold file itself carries (unless the caller hands it another manifold)."""
        path = Path(path)
        base = path.with_suffix("")
        if manifold_file is None:
            manifold_file = base.with_suffix(".manifold.msgpack").name
            self.manifold.save(path.parent / manifold_file)
        if fdelta_file is None:
            fdelta_file = base.with_suffix(".fdelta.msgpack").name
            self.fdelta.save(path.parent / fdelta_file)
        for name in (manifold_file, fdelta_file):
            if not (path.parent / name).is_file():
                raise FileNotFoundError(f"{path.parent / name}: the model saved with {path} must sit beside it")
        rules = self.rules.to_dict()
        write_model(path, "transfer", self.params, config=self.config,
                    arrays={"encoder_mean": self.encoder_mean, "encoder_std": self.encoder_std},
                    settings={"manifold_file": manifold_file, "fdelta_file": fdelta_file, "rules": rules}, info=self.info)


# ------------------------------------------------------------------------------ encoder input


def _physical(model: TransferModel, x):
    m = model.manifold
    return m.feature_norm.denormalize(mm.per_joint(m, x))


def encoder_input(model: TransferModel, x):
    """Manifold-normalised features (either layout) → the graph encoders' input ``(..., T, J, 12)``."""
    return model.encoder_norm.normalize(hide_root(_physical(model, x)))


_hide_root_jit = jax.jit(hide_root)  # compiled once per shape


def encoder_stats(features: np.ndarray):
    """``(mean, std)`` ``(J, 12)`` of :func:`hide_root` over physical feature windows ``(N, T, J, 12)``;
    the std pooled within each 3-vector group (as the dataset's statistics are)."""
    hid = np.asarray(_hide_root_jit(jnp.asarray(features, jnp.float32)), np.float64)
    hid = hid.reshape((-1,) + hid.shape[-2:])
    mean = hid.mean(axis=0)
    J = mean.shape[0]
    var = ((hid - mean) ** 2).mean(axis=0).reshape(J, 4, 3).mean(axis=-1)
    std = np.maximum(np.repeat(np.sqrt(var), 3, axis=-1).reshape(J, 12), 1e-4)
    return mean.astype(np.float32), std.astype(np.float32)


# ------------------------------------------------------------------------------ codes and generation


def _apply(model: TransferModel, method, *args, rng=None, **kw):
    rngs = {"dropout": rng} if rng is not None else {}
    return model.net.apply({"params": model.params}, *args, method=method, rngs=rngs, **kw)


def style_codes(model: TransferModel, x):
    """z_s (four levels, fine to coarse) of manifold-normalised windows ``(B, T, J, 12)``."""
    return _apply(model, Generator.style, encoder_input(model, x))


def contact_code(model: TransferModel, x):
    """z_ct ``(B, T/4, 5, C)`` of manifold-normalised windows."""
    return _apply(model, Generator.contact, encoder_input(model, x))


def trajectory_code(model: TransferModel, h):
    """z_tj ``(B, T/8, C)`` of normalised hip windows ``(B, T, 3)``."""
    return _apply(model, Generator.trajectory, h)


def generate(model: TransferModel, z_s, z_ct, z_tj, hip_base=None, rng=None):
    """``(H, z)``: the normalised hip ``(B, T, 3)`` and the latent ``(B, *latent)`` from the three codes
    (``rng``: dropout, training only). ``hip_base``: the normalised hip signal z_tj was made from (needed,
    and added to the head's output, only with the ``hip_residual`` departure; ignored otherwise)."""
    base = hip_base if model.config.hip_residual else None
    return _apply(model, Generator.generate, z_s, z_ct, z_tj, hip_base=base, deterministic=rng is None, rng=rng)


def encode_mean(model: TransferModel, x, h=None):
    """The frozen manifold encoder's posterior mean μ of normalised features ``(B, T, J, 12)`` along their
    normalised hip ``(B, T, 3)`` (zeros when None, as L_style uses it)."""
    m = model.manifold
    flat = x.reshape(x.shape[:-2] + (m.num_joints * 12,))
    h = jnp.zeros(flat.shape[:-1] + (3,), flat.dtype) if h is None else h
    mu, _ = m.net.apply({"params": m.params}, flat, h, method=Manifold.encode)
    return mu


def decode_motion(model: TransferModel, z, H):
    """The frozen manifold decoder D(z, H) on normalised inputs → normalised features ``(B, T, J, 12)``."""
    m = model.manifold
    y = m.net.apply({"params": m.params}, z, H, method=Manifold.decode)
    return y.reshape(y.shape[:-1] + (m.num_joints, 12))


# ------------------------------------------------------------------------------ storage


def init_params(cfg: GeneratorConfig, graph: GraphLevels, joints: int, frames: int, rng=None):
    net = Generator(cfg, graph)
    x = jnp.zeros((1, frames, joints, 12))
    return net.init({"params": jax.random.PRNGKey(0) if rng is None else rng}, x, x, jnp.zeros((1, frames, 3)))["params"]


def param_template(cfg: GeneratorConfig, graph: GraphLevels, joints: int, frames: int):
    """The parameters' structure, shapes and dtypes (nothing computed): what loading fills in. Traced once per
    configuration (0.3-0.8 s each time otherwise) and handed out as a fresh tree each call; the dtypes are the
    ones ``init_params`` gives now (float64 leaves under ``jax.enable_x64``, float32 otherwise), as the other
    models' templates, whichever mode traced it first."""
    return jax.tree_util.tree_map(lambda t: t, _param_template(cfg, graph, joints, frames, jnp.result_type(float)))


@functools.lru_cache(maxsize=16)
def _param_template(cfg: GeneratorConfig, graph: GraphLevels, joints: int, frames: int, _float_dtype):
    return jax.eval_shape(lambda: init_params(cfg, graph, joints, frames))


def departures(model: TransferModel) -> list[str]:
    """How this generator departs from the paper's method, from its configuration and the loss weights it
    was trained with (``info["loss_weights"]``, recorded by training and carried into exported files, and
    ``info["loss_weights_by_stage"]``, the runs of its ``--init-from`` chain that export records), and its
    dials: one sentence each; the reduced widths of a ``cpu`` configuration are not listed."""
    from .losses import LossWeights

    out = []
    if model.config.hip_residual:
        out.append("the hip head predicts a correction to the hip signal the trajectory code was made from (the "
                   "paper's head predicts the whole signal)")
    paper = LossWeights()
    stages = (model.info or {}).get("loss_weights_by_stage") or []
    for k, v in ((model.info or {}).get("loss_weights") or {}).items():
        values = [st["weights"].get(k, getattr(paper, k, v)) for st in stages]
        if k not in ("style_labels", "path_unit_cm") and len({float(x) for x in values}) > 1:  # changed along the chain
            runs = []  # consecutive runs of one weight merged
            for x, st in zip(values, stages):
                if runs and runs[-1][0] == float(x):
                    runs[-1][1] += int(st["steps"])
                else:
                    runs.append([float(x), int(st["steps"])])
            steps = ", then ".join(f"{x:g} for {n:,} steps" for x, n in runs)
            out.append(f"the {k} loss term is weighted {steps} (the paper: {getattr(paper, k):g})")
            continue
        if k == "style_labels":
            out += [f"L_style is weighted {float(w):g} on the pairs whose style motion is {label} (the paper "
                    "weighs every pair alike)" for label, w in v if float(w) != 1]
            continue
        if k == "path_unit_cm" or getattr(paper, k, v) == v:
            continue
        if getattr(paper, k) == 0:  # a term the paper's loss does not have
            out.append(f"{_ADDED_TERMS.get(k, f'the {k} term')}, not in the paper, is added to the loss with weight {v:g}")
        else:
            out.append(f"the {k} loss term is weighted {v:g} (the paper: {getattr(paper, k):g})")
    rules = getattr(model, "rules", None) or InferenceRules()  # a description without rules: the paper's
    if rules.trajectory_dial in ("path", "anchored"):
        start = "the content's own" if rules.trajectory_dial == "anchored" else "the generator's"
        out.append(f"the trajectory weight moves the slow part of the output's hip signal (its {rules.slow_frames}-"
                   f"frame moving average) from {start} towards the trajectory motion's, the codes staying the "
                   "content's (the paper interpolates the trajectory code z_tj)")
    if rules.style_dial == "gait":
        out.append("the style weight also moves the output's gait (its hip's fast part: each step's surge, sway and "
                   "turn) towards the style motion's, re-timed into the output's own steps and re-centred so that "
                   "it adds no path (the paper interpolates the style codes z_s alone)")
    contact = rules.contact_dial
    if contact in ("gait", "timing"):
        in_step = (", the two registered in time by their gait phase and blended in step, so that the steps fall "
                   "between the two motions' times") if contact == "timing" else ""
        out.append(f"the contact weight moves the rest of the output's hip signal (what its {rules.slow_frames}-frame "
                   "moving average leaves: each step's surge, sway and turn) from the content's towards the contact "
                   f"motion's{in_step}, the codes and the path staying the content's (the paper interpolates the "
                   "contact-timing code z_ct)")
    return out


# what the loss terms outside the paper's are, as departures() names them
_ADDED_TERMS = {"foot": "a foot-sliding term (Fv with the content's foot heights as weights)",
                "latent": "a latent term (the generator's z against the encoder's μ of the real motion)",
                "latent_self": "a self-consistency term (G_scc's z against the encoder's μ of its own motion)",
                "hip_rec": "a hip reconstruction term (‖H_ccc − h_c‖₁ + ‖H_sss − h_s‖₁)"}


def config_from_json(d: dict) -> GeneratorConfig:
    return GeneratorConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def load(path=None, step=None, manifold=None, fdelta=None) -> TransferModel:
    """A training workdir (its latest checkpoint or ``step``; the manifold and f_δ it was trained with,
    unless given), a ``.msgpack`` file saved by :meth:`TransferModel.save`, or the bundled default. A file
    gives the model by the inference rules it was saved with (files saved before it recorded them: the manifold's
    own), unless ``manifold`` is given, which keeps its own rules; a workdir reconstructs by its manifold's. The
    dials are the file's (files saved before they recorded them, and workdirs: the paper's ``"code"``)."""
    stored = read_model(DEFAULT_TRANSFER if path is None else path, "transfer", step)
    own_manifold = manifold is None
    if stored.is_workdir:
        manifold = manifold if manifold is not None else mm.load(stored.setting("manifold"))
        fdelta = fdelta if fdelta is not None else fdm.load(stored.setting("fdelta"))
    else:
        manifold = manifold if manifold is not None else mm.load(stored.path.parent / stored.setting("manifold_file"))
        fdelta = fdelta if fdelta is not None else fdm.load(stored.path.parent / stored.setting("fdelta_file"))
    cfg = config_from_json(stored.config)
    graph = skeleton_graph(manifold.skeleton, manifold.profile)
    params, step = stored.params(param_template(cfg, graph, manifold.num_joints, manifold.window))
    info = stored.info
    if stored.is_workdir:
        weights = stored.setting("weights", None)
        info = {"step": step, "workdir": str(stored.path), **({"loss_weights": weights} if weights is not None else {})}
    stored_rules = stored.setting("rules", {})
    # the file's reconstruction, unless it is a workdir, it predates recording one, or a manifold is handed in:
    # then the manifold's own
    own = own_manifold and not stored.is_workdir and bool(set(InferenceRules().reconstruction()) & set(stored_rules))
    recon = manifold.rules.reconstruction()
    rules = InferenceRules(**({**recon, **stored_rules} if own else {**stored_rules, **recon}))
    model = TransferModel(cfg, params, stored.array("encoder_mean"), stored.array("encoder_std"), manifold, fdelta, graph,
                          info)
    return model.with_rules(rules)
