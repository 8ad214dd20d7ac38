"""The style-transfer generator's torch twin (the network of :mod:`jaxcontact.nn.generator`, its layout and
parameter names the Flax module's, so :func:`jaxcontact.torch.flax_to_state_dict` maps one to the other).

Tensors are batch-first and channels-last as in Flax: motions ``(B, T, J, 12)`` (the graph encoders' input,
the hip hidden and normalised: :func:`jaxcontact.transfer.encoder_input`), hip ``(B, T, 3)`` (the manifold's
normalised units). ``style(x)`` gives the four style levels, ``contact(x)`` z_ct, ``trajectory(h)`` z_tj,
``generate(z_s, z_ct, z_tj, hip_base)`` the hip signal H and the latent z; ``forward(x_s, x_ct, h)`` chains
them, as ``Generator.__call__`` does.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ..nn.generator import TIME_FACTOR, GeneratorConfig, check_generate
from ..nn.graph import GraphLevels
from ..core.rules import InferenceRules
from ..transfer.hip_parts import dialled_hip, gait_phase, hide_root, retime, sinusoid_fits, slow_part
from .nets import Block

__all__ = ["Generator", "Transfer", "GraphConv", "TemporalConv", "STGCNBlock", "StyleBlock", "hide_root", "sinusoidal_positions",
           "slow_part", "gait_phase", "retime"]


def _buffer(a) -> torch.Tensor:
    return torch.as_tensor(np.asarray(a, np.float32))


def instance_norm(x, dims=(1, 2), eps: float = 1e-5):
    """Instance normalisation without affine parameters over ``dims`` (the biased variance, as jnp.var)."""
    mean = x.mean(dim=dims, keepdim=True)
    var = ((x - mean) ** 2).mean(dim=dims, keepdim=True)
    return (x - mean) / torch.sqrt(var + eps)


def pool_nodes(x, P):
    return torch.einsum("btvc,vw->btwc", x, P.to(x.dtype))


def pool_time(x, factor: int = 2):
    B, T = x.shape[:2]
    T2 = T // factor
    return x[:, : T2 * factor].reshape((B, T2, factor) + tuple(x.shape[2:])).mean(dim=2)


class TemporalConv(nn.Module):
    """A kernel × 1 convolution over time with reflect padding, ``(B, T, V, C) -> (B, T, V, features)``: a
    Conv1d over time with the nodes moved into the batch, its weight ``(features, C, kernel)`` and bias this
    module's own (the Flax layer's ``kernel (kernel, 1, C, features)`` and ``bias``)."""

    def __init__(self, channels: int, features: int, kernel: int):
        super().__init__()
        self.weight = nn.Parameter(torch.zeros(features, channels, kernel))
        self.bias = nn.Parameter(torch.zeros(features))
        self.kernel = kernel

    def forward(self, x):
        B, T, V, C = x.shape
        y = x.permute(0, 2, 3, 1).reshape(B * V, C, T)
        pad = (self.kernel - 1) // 2
        if pad:
            y = F.pad(y, (pad, self.kernel - 1 - pad), mode="reflect")
        y = F.conv1d(y, self.weight, self.bias)
        return y.reshape(B, V, -1, T).permute(0, 3, 1, 2)


class GraphConv(nn.Module):
    """ST-GCN's spatial convolution: a 1×1 projection to K·F channels, then ``Σ_k X_k (A_k ⊙ M_k)``."""

    def __init__(self, channels: int, features: int, A):
        super().__init__()
        A = _buffer(A)
        self.register_buffer("A", A, persistent=False)
        self.edge_importance = nn.Parameter(torch.ones_like(A))
        self.proj = nn.Linear(channels, A.shape[0] * features)
        self.features = features

    def forward(self, x):
        K = self.A.shape[0]
        h = self.proj(x).reshape(tuple(x.shape[:-1]) + (K, self.features))
        return torch.einsum("btvkc,kvw->btwc", h, self.A.to(x.dtype) * self.edge_importance)


class STGCNBlock(nn.Module):
    """[instance norm] → LeakyReLU(0.2) → graph conv → temporal conv; ``residual``: ``x + residual · block(x)``."""

    def __init__(self, channels: int, features: int, kernel: int, A, norm: bool, residual: float | None = None):
        super().__init__()
        self.gcn = GraphConv(channels, features, A)
        self.tcn = TemporalConv(features, features, kernel)
        self.norm, self.residual = norm, residual

    def forward(self, x):
        h = instance_norm(x) if self.norm else x
        h = self.tcn(self.gcn(F.leaky_relu(h, 0.2)))
        return h if self.residual is None else x + self.residual * h


class GraphEncoder(nn.Module):
    """The style (``norm=False``) or contact-timing (``norm=True``) graph encoder; four levels out."""

    def __init__(self, cfg: GeneratorConfig, graph: GraphLevels, norm: bool):
        super().__init__()
        ch, k = cfg.channels, cfg.kernels
        self.embed = nn.Linear(12, ch[0])
        self.joints = STGCNBlock(ch[0], ch[1], k[0], graph.A(0), norm)
        self.mids = STGCNBlock(ch[1], ch[2], k[1], graph.A(1), norm)
        self.parts = STGCNBlock(ch[2], ch[3], k[2], graph.A(2), norm)
        self.bottleneck = STGCNBlock(ch[3], ch[3], k[3], graph.A(2), norm, residual=0.1)
        self.register_buffer("P0", _buffer(graph.P(0)), persistent=False)
        self.register_buffer("P1", _buffer(graph.P(1)), persistent=False)

    def forward(self, x):
        l1 = self.joints(self.embed(x))
        l2 = self.mids(pool_time(pool_nodes(l1, self.P0)))
        l3 = self.parts(pool_time(pool_nodes(l2, self.P1)))
        return l1, l2, l3, self.bottleneck(l3)


class TrajectoryCNN(nn.Module):
    """3 blocks of a per-frame linear layer and three residual kernel-3 convolutions, each pooled by 2."""

    def __init__(self, cfg: GeneratorConfig):
        super().__init__()
        self.widths = cfg.trajectory
        prev = 3
        for b, w in enumerate(cfg.trajectory):
            setattr(self, f"linear_{b}", nn.Linear(prev, w))
            for r in range(3):
                setattr(self, f"res_{b}_{r}", TemporalConv(w, w, 3))
            prev = w

    def forward(self, h):
        x = h
        for b in range(len(self.widths)):
            x = getattr(self, f"linear_{b}")(x)
            for r in range(3):
                x = x + F.leaky_relu(getattr(self, f"res_{b}_{r}")(x[:, :, None, :])[:, :, 0, :], 0.2)
            x = pool_time(x)
        return x


class AdaIN(nn.Module):
    def __init__(self, channels: int, style_channels: int, style_dim: int):
        super().__init__()
        self.style_in = nn.Linear(style_channels, style_dim)
        self.mlp_0 = nn.Linear(style_dim, style_dim)
        self.mlp_1 = nn.Linear(style_dim, 2 * channels)

    def forward(self, x, s):
        C = x.shape[-1]
        st = F.leaky_relu(self.style_in(s.mean(dim=1)), 0.2)
        gb = self.mlp_1(F.leaky_relu(self.mlp_0(st), 0.2))[:, None]
        return (1.0 + gb[..., :C]) * instance_norm(x, dims=(1,)) + gb[..., C:]


class BodyPartAttention(nn.Module):
    def __init__(self, channels: int, style_channels: int, dim: int):
        super().__init__()
        self.query = nn.Linear(channels, dim)
        self.key = nn.Linear(style_channels, dim)
        self.value = nn.Linear(style_channels, channels)
        self.out = nn.Linear(channels, channels)
        self.dim = dim

    def forward(self, x, s):
        q, k, v = (a.transpose(1, 2) for a in (self.query(x), self.key(s), self.value(s)))  # (B, V, T, ·)
        w = torch.softmax(torch.einsum("bvtd,bvsd->bvts", q, k) / math.sqrt(self.dim), dim=-1)
        return x + self.out(torch.einsum("bvts,bvsc->bvtc", w, v).transpose(1, 2))


class StyleBlock(nn.Module):
    """Motion Puzzle's body-part style block; ``residual`` adds the input."""

    def __init__(self, channels: int, features: int, style_channels: int, kernel: int, A, style_dim: int,
                 attention_dim: int, residual: bool = False):
        super().__init__()
        self.adain = AdaIN(channels, style_channels, style_dim)
        self.gcn_0 = GraphConv(channels, features, A)
        self.tcn_0 = TemporalConv(features, features, kernel)
        self.attention = BodyPartAttention(features, style_channels, attention_dim)
        self.gcn_1 = GraphConv(features, features, A)
        self.tcn_1 = TemporalConv(features, features, kernel)
        self.residual = residual

    def forward(self, x, s):
        h = self.tcn_0(self.gcn_0(F.leaky_relu(self.adain(x, s), 0.2)))
        h = self.attention(h, s)
        h = self.tcn_1(self.gcn_1(F.leaky_relu(h, 0.2)))
        return x + h if self.residual else h


def sinusoidal_positions(frames: int, width: int, dtype=torch.float32):
    """The transformer's positional encoding ``(frames, width)``, computed in float64 and given in ``dtype``."""
    pos = torch.arange(frames, dtype=torch.float64)[:, None]
    angle = pos / torch.pow(torch.tensor(10000.0, dtype=torch.float64),
                            torch.arange(0, width, 2, dtype=torch.float64)[None, :] / width)
    pe = torch.zeros(frames, width, dtype=torch.float64)
    pe[:, 0::2] = torch.sin(angle)
    pe[:, 1::2] = torch.cos(angle[:, : width // 2])
    return pe.to(dtype)


class Generator(nn.Module):
    """G(M_s, M_ct, M_h) on one skeleton's graph levels (see the module docstring)."""

    def __init__(self, cfg: GeneratorConfig, graph: GraphLevels):
        super().__init__()
        self.cfg = cfg
        ch, k = cfg.channels, cfg.kernels
        self.style_encoder = GraphEncoder(cfg, graph, norm=False)
        self.contact_encoder = GraphEncoder(cfg, graph, norm=True)
        self.trajectory_cnn = TrajectoryCNN(cfg)
        self.fuse_tj = nn.Linear(cfg.trajectory[-1], ch[3])
        self.fuse = nn.Linear(2 * ch[3], ch[3])
        sd, ad = cfg.style_dim, cfg.attention_dim
        self.dec_bottleneck = StyleBlock(ch[3], ch[3], ch[3], k[3], graph.A(2), sd, ad, residual=True)
        self.dec_parts = StyleBlock(ch[3], ch[2], ch[3], k[2], graph.A(2), sd, ad)
        self.dec_mids = StyleBlock(ch[2], ch[1], ch[2], k[1], graph.A(1), sd, ad)
        self.dec_joints = StyleBlock(ch[1], ch[0], ch[1], k[0], graph.A(0), sd, ad)
        self.register_buffer("U0", _buffer(graph.U(0)), persistent=False)
        self.register_buffer("U1", _buffer(graph.U(1)), persistent=False)
        self.to_width = nn.Linear(len(graph.adjacency[0][0]) * ch[0], cfg.width)
        self.latent_tokens = nn.Parameter(torch.zeros(cfg.latent_tokens, cfg.width))
        for i in range(cfg.layers):
            setattr(self, f"blocks_{i}", Block(cfg))
        self.hip_head = nn.Linear(cfg.width, 3)
        self.z_head = nn.Linear(cfg.width, cfg.latent_width)

    def style(self, x):
        return self.style_encoder(x)

    def contact(self, x):
        return self.contact_encoder(x)[3]

    def trajectory(self, h):
        return self.trajectory_cnn(h)

    def generate(self, z_s, z_ct, z_tj, hip_base=None):
        c = self.cfg
        check_generate(c, hip_base, z_ct)
        B, T4, P, _ = z_ct.shape
        T = 4 * T4
        tj = F.interpolate(z_tj.transpose(1, 2), size=T4, mode="linear", align_corners=False).transpose(1, 2)
        tj = self.fuse_tj(tj)[:, :, None, :].expand(B, T4, P, c.channels[3])
        x = self.fuse(torch.cat([z_ct, tj], dim=-1))
        l1, l2, l3, l4 = z_s
        x = self.dec_parts(self.dec_bottleneck(x, l4), l3)
        x = self.dec_mids(torch.repeat_interleave(pool_nodes(x, self.U1), 2, dim=1), l2)
        x = self.dec_joints(torch.repeat_interleave(pool_nodes(x, self.U0), 2, dim=1), l1)
        f = self.to_width(x.reshape(B, T, -1)) + sinusoidal_positions(T, c.width, x.dtype)
        f = torch.cat([f, self.latent_tokens.expand(B, -1, -1)], dim=1)
        for i in range(c.layers):
            f = getattr(self, f"blocks_{i}")(f)
        H = self.hip_head(f[:, :T])
        return (H + hip_base if c.hip_residual else H), self.z_head(f[:, T:])

    def forward(self, x_s, x_ct, h):
        return self.generate(self.style(x_s), self.contact(x_ct), self.trajectory(h), hip_base=h)


def _gait_fits(T: int, dtype):
    """:func:`jaxcontact.transfer.hip_parts.sinusoid_fits` (float64 numpy, cached per length) as tensors of ``dtype``."""
    return tuple(torch.tensor(a, dtype=dtype) for a in sinusoid_fits(T))


class Transfer(nn.Module):
    """Style transfer with three dials (:func:`jaxcontact.transfer.transfer`) in torch: physical windows in,
    the output's physical features ``(B, T, J, 12)``, hip ``(B, T, 3)`` and latent out, through the generator
    twin and the manifold twin's decoder. Each motion is ``(features (B, T, J, 12), hip (B, T, 3))``; the
    weights are floats or tensors broadcasting against the batch ``(B, 1, ...)``.

    The dials are the model's: ``trajectory_dial = contact_dial = style_dial = "code"`` is the paper's rule (z_s
    level by level, z_ct and z_tj interpolated); ``"path"``, ``"anchored"``, ``"gait"`` and ``"timing"`` are this
    project's departures (the slow and fast parts of the hip signal, the ``"timing"`` contact dial and the
    ``"gait"`` style dial through ``fdelta``, f_δ on the raw hip: :class:`jaxcontact.torch.FdeltaExport`). The animation of the output: :func:`jaxcontact.torch.animation_module`."""

    def __init__(self, generator: Generator, manifold, feature_mean, feature_std, hip_std, encoder_mean, encoder_std,
                 trajectory_dial: str = "code", contact_dial: str = "code", slow_frames: int = 31, fdelta=None,
                 style_dial: str = "code"):
        super().__init__()
        from ..core.rules import CONTACT_DIALS, STYLE_DIALS, TRAJECTORY_DIALS

        if trajectory_dial not in TRAJECTORY_DIALS or contact_dial not in CONTACT_DIALS or style_dial not in STYLE_DIALS:
            raise ValueError(f"the dials must be one of {TRAJECTORY_DIALS}, {CONTACT_DIALS} and {STYLE_DIALS}, got "
                             f"{trajectory_dial!r}, {contact_dial!r} and {style_dial!r}")
        if contact_dial == "timing" and fdelta is None:
            raise ValueError("the 'timing' contact dial reads the gait through f_δ: pass fdelta")
        if style_dial == "gait" and fdelta is None:
            raise ValueError("the 'gait' style dial reads the gait through f_δ: pass fdelta")
        self.generator, self.manifold, self.fdelta = generator, manifold, fdelta
        self.trajectory_dial, self.contact_dial, self.slow_frames = trajectory_dial, contact_dial, int(slow_frames)
        self.style_dial = style_dial
        # the dials' fields of the rules the shared hip maths reads (jaxcontact.transfer.hip_parts)
        self.rules = InferenceRules(trajectory_dial=trajectory_dial, contact_dial=contact_dial,
                                    slow_frames=int(slow_frames), style_dial=style_dial)
        for name, a in (("feature_mean", feature_mean), ("feature_std", feature_std), ("hip_std", hip_std),
                        ("encoder_mean", encoder_mean), ("encoder_std", encoder_std)):
            self.register_buffer(name, _buffer(a))
        # the gait fits are numpy constants: torch.compile calls them outside its graph (imported here, not
        # with the module: torch.compiler.disable loads torch._dynamo)
        self._gait_fits = torch.compiler.disable(_gait_fits) if contact_dial == "timing" or style_dial == "gait" else None

    def _normalised(self, motion, role: str, frames: int | None = None):
        f, h = motion
        J = self.feature_mean.shape[0]
        if f.dim() != 4 or tuple(f.shape[2:]) != (J, 12):
            raise ValueError(f"the {role} windows' features must be (B, T, {J}, 12) for this model, got {tuple(f.shape)}")
        if tuple(h.shape) != tuple(f.shape[:2]) + (3,):
            raise ValueError(f"the {role} windows' hip must be {tuple(f.shape[:2]) + (3,)}, got {tuple(h.shape)}")
        if f.shape[1] % TIME_FACTOR:
            raise ValueError(f"windows must have a multiple of {TIME_FACTOR} frames, got {f.shape[1]} ({role})")
        if frames is not None and f.shape[1] != frames:
            raise ValueError(f"the {role} windows have {f.shape[1]} frames, the content's {frames}")
        return (f - self.feature_mean) / self.feature_std, h / self.hip_std

    def _encoder_input(self, x):  # manifold-normalised → the graph encoders' input, as encoder_input does
        return (hide_root(x * self.feature_std + self.feature_mean) - self.encoder_mean) / self.encoder_std

    @staticmethod
    def _weight(w, like):
        """A weight (a float, or one per pair) shaped to broadcast against ``like`` ``(B, ...)``."""
        w = torch.as_tensor(w, dtype=like.dtype)
        return w.reshape(w.shape + (1,) * (like.dim() - w.dim())) if w.dim() else w

    def _lerp(self, a, b, w):
        w = self._weight(w, a)
        return (1.0 - w) * a + w * b

    def _contact_probability(self, H):  # f_δ's smooth probability of a normalised hip, as fdelta.probability,
        # with no gradient through it (as the JAX side's stop_gradient)
        from ..nn.contact_net import SURROGATE_SLOPE

        return torch.sigmoid(self.fdelta.logits(H * self.hip_std) * SURROGATE_SLOPE).detach()

    def forward(self, content, style, contact=None, trajectory=None, style_weight=1.0, contact_weight=0.0,
                trajectory_weight=0.0):
        contact = style if contact is None else contact
        trajectory = style if trajectory is None else trajectory
        xc, hc = self._normalised(content, "content")
        T = xc.shape[1]
        (xs, hs), (xk, hk), (_, ht) = (self._normalised(m, r, T) for m, r in
                                       ((style, "style"), (contact, "contact"), (trajectory, "trajectory")))
        g = self.generator
        path, split_contact = self.trajectory_dial in ("path", "anchored"), self.contact_dial != "code"
        ec = self._encoder_input(xc)  # the content's, for both of its codes
        z_s = tuple(self._lerp(a, b, style_weight) for a, b in zip(g.style(ec), g.style(self._encoder_input(xs))))
        if split_contact:
            z_ct = g.contact(ec)
        else:
            z_ct = self._lerp(g.contact(ec), g.contact(self._encoder_input(xk)), contact_weight)
        if path:
            z_tj, base = g.trajectory(hc), hc
        else:
            z_tj = self._lerp(g.trajectory(hc), g.trajectory(ht), trajectory_weight)
            base = self._lerp(hc, ht, trajectory_weight)
        H0, z = g.generate(z_s, z_ct, z_tj, hip_base=base)
        fits = self._gait_fits(H0.shape[1], H0.dtype) if self._gait_fits is not None else None
        H, _ = dialled_hip(H0, hc, hs, hk, ht, self.rules, style_weight=self._weight(style_weight, H0[:, 0, 0]),
                        contact_weight=self._weight(contact_weight, H0[:, 0, 0]),
                        trajectory_weight=self._weight(trajectory_weight, H0[:, 0, 0]),
                        probability=self._contact_probability if self.fdelta is not None else None, fits=fits)
        y = self.manifold.decode(z, H)
        y = y.reshape(tuple(y.shape[:-1]) + (-1, 12)) * self.feature_std + self.feature_mean
        return y, H * self.hip_std, z
