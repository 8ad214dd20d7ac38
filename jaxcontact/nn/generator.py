"""The style-transfer generator G(M_s, M_ct, M_h) (main paper §3.2, supplement §1.2.2; spec §2.2–2.6).

* **Style encoder** (Motion Puzzle's style encoder, no normalisation): a 1×1 embedding of the 12
  channels of each joint, then spatio-temporal graph blocks on the joint graph (temporal kernel 7,
  distance partition with max hop 2), pooled to the 10 mid nodes and by 2 in time (kernel 5, max hop 1),
  to the 5 body parts and by 2 again (kernel 5), and a residual bottleneck (kernel 3, scale 0.1). Its four
  outputs, fine to coarse, are the style code z_s.
* **Contact-timing encoder**: the same stack with instance normalisation in every block; z_ct is its
  bottleneck output ``(T/4, 5, C)``.
* **Trajectory CNN** on the hip signal alone: 3 blocks (per-frame linear layer + three residual
  kernel-3 convolutions, then average pooling by 2), widths 16 / 32 / 32: z_tj ``(T/8, 32)``.
* **Fusion** (ASSUMED, the paper does not say how): z_tj linearly resampled to T/4, a linear map to the
  bottleneck width broadcast over the 5 parts, concatenated with z_ct and mixed by a linear layer.
* **AdaIN decoder** (Motion Puzzle's decoder): a residual body-part style block at the bottleneck, then
  style blocks at the parts, mid and joint levels (unpooling nodes and doubling time between them), fed
  z_s coarse to fine. A style block is per-body-part AdaIN ((1 + γ)·IN(x) + β with γ, β from the
  time-pooled style feature of that node), a graph and a temporal convolution, per-body-part attention
  (content frames attend to the style frames of the same node), and a second graph and temporal
  convolution.
* **Transformer**: the decoder's ``(T, J·C)`` output through a linear layer, sinusoidal positions, the
  manifold's number of learnable latent tokens appended, post-norm transformer layers; a per-frame
  linear head gives the hip signal H (in the manifold's normalised hip units) and a linear head on the
  tokens gives z in the manifold's latent shape. z is deterministic.

All arrays are channels-last: motions ``(B, T, J, 12)``, hip ``(B, T, 3)``.
"""

from __future__ import annotations

import dataclasses
import math

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np

from .graph import GraphLevels, GraphConv, STGCNBlock, instance_norm, pool_nodes, pool_time, temporal_conv, upsample_time
from .transformer import Block

__all__ = ["GeneratorConfig", "Generator", "StyleCodes", "check_generate", "sinusoidal_positions", "TIME_FACTOR"]

TIME_FACTOR = 8  # the trajectory code is T/8 frames long: windows are multiples of 8 frames


@dataclasses.dataclass(frozen=True)
class GeneratorConfig:
    """The defaults are the paper's (``paper``) where it gives them, Motion Puzzle's otherwise.

    ``channels``: the embedding width and the widths of the joint, mid and part levels (the bottleneck
    keeps the last). ``kernels``: temporal kernels of the joint, mid, part and bottleneck blocks (the
    decoder mirrors them). ``trajectory``: the trajectory CNN's widths. ``style_dim``: AdaIN's hidden width.
    ``attention_dim``: the query/key width of the body-part attention (ASSUMED 64). ``width``, ``layers``,
    ``heads``, ``ffn``, ``dropout``: the transformer (3 layers of width 256 in the paper; heads, FFN and
    dropout ASSUMED from the manifold). ``latent_tokens``, ``latent_width``: the manifold's latent shape
    (set from the manifold the generator is trained with). ``hip_residual``: False is the paper's head (a
    linear layer gives H); True (a departure) adds that layer's output to the hip signal the trajectory
    code was made from (``hip_base`` of :meth:`Generator.generate`), so the head predicts a correction.
    """

    channels: tuple[int, int, int, int] = (64, 128, 256, 512)
    kernels: tuple[int, int, int, int] = (7, 5, 5, 3)
    trajectory: tuple[int, int, int] = (16, 32, 32)
    style_dim: int = 128
    attention_dim: int = 64
    width: int = 256
    layers: int = 3
    heads: int = 4
    ffn: int = 1024
    dropout: float = 0.1
    latent_tokens: int = 8
    latent_width: int = 256
    max_frames: int = 256
    hip_residual: bool = False

    def __post_init__(self):
        for name in ("channels", "kernels", "trajectory"):
            object.__setattr__(self, name, tuple(int(v) for v in getattr(self, name)))
        if len(self.channels) != 4 or len(self.kernels) != 4 or len(self.trajectory) != 3:
            raise ValueError("GeneratorConfig needs 4 channels, 4 kernels and 3 trajectory widths, got "
                             f"{self.channels}, {self.kernels}, {self.trajectory}")
        if self.width % self.heads:
            raise ValueError(f"width {self.width} is not divisible by {self.heads} heads")


def check_generate(cfg: GeneratorConfig, hip_base, z_ct) -> None:
    """What ``generate`` needs (this network's and its torch twin's): ``hip_base`` for the residual hip head,
    and a contact code of no more than ``max_frames / 4`` frames."""
    if cfg.hip_residual and hip_base is None:
        raise ValueError("a generator with hip_residual=True needs hip_base, the hip signal z_tj was made from")
    if 4 * z_ct.shape[1] > cfg.max_frames:
        raise ValueError(f"{4 * z_ct.shape[1]} frames exceed the generator's {cfg.max_frames}")


class StyleCodes(tuple):
    """z_s: the style encoder's four levels, fine to coarse: ``(T, J, C1)``, ``(T/2, 10, C2)``,
    ``(T/4, 5, C3)``, ``(T/4, 5, C3)`` (with a batch axis in front)."""


def sinusoidal_positions(frames: int, width: int) -> np.ndarray:
    """The transformer's sinusoidal positional encoding ``(frames, width)``, a constant computed in float64
    (the network adds it in its own dtype, so a float64 network gets it to float64 precision and a float32
    one the correctly rounded values, as a twin in another library computing it the same way does)."""
    pos = np.arange(frames, dtype=np.float64)[:, None]
    angle = pos / np.power(10000.0, np.arange(0, width, 2, dtype=np.float64)[None, :] / width)
    pe = np.zeros((frames, width))
    pe[:, 0::2] = np.sin(angle)
    pe[:, 1::2] = np.cos(angle[:, : width // 2])
    return pe


class GraphEncoder(nn.Module):
    """The style (``norm=False``, all four levels) or contact-timing (``norm=True``) graph encoder."""

    cfg: GeneratorConfig
    graph: GraphLevels
    norm: bool

    @nn.compact
    def __call__(self, x):
        c, g = self.cfg, self.graph
        ch, k = c.channels, c.kernels
        h = nn.Dense(ch[0], name="embed")(x)
        l1 = STGCNBlock(ch[1], k[0], g.A(0), self.norm, name="joints")(h)
        h = pool_time(pool_nodes(l1, g.P(0)))
        l2 = STGCNBlock(ch[2], k[1], g.A(1), self.norm, name="mids")(h)
        h = pool_time(pool_nodes(l2, g.P(1)))
        l3 = STGCNBlock(ch[3], k[2], g.A(2), self.norm, name="parts")(h)
        l4 = STGCNBlock(ch[3], k[3], g.A(2), self.norm, residual=0.1, name="bottleneck")(l3)
        return (l1, l2, l3, l4)


class TrajectoryCNN(nn.Module):
    cfg: GeneratorConfig

    @nn.compact
    def __call__(self, h):
        x = h
        for b, w in enumerate(self.cfg.trajectory):
            x = nn.Dense(w, name=f"linear_{b}")(x)
            for r in range(3):
                y = x[:, :, None, :]  # (B, T, 1, C): one node
                y = temporal_conv(y, w, 3, f"res_{b}_{r}")[:, :, 0, :]
                x = x + nn.leaky_relu(y, 0.2)
            x = pool_time(x)
        return x


class AdaIN(nn.Module):
    """Per-node AdaIN: ``(1 + γ)·IN(x) + β`` with γ, β ``(B, 1, V, C)`` from the style feature of each node
    averaged over time (1×1 conv to ``style_dim``, LeakyReLU, then an MLP to 2C)."""

    style_dim: int

    @nn.compact
    def __call__(self, x, s):
        C = x.shape[-1]
        st = nn.leaky_relu(nn.Dense(self.style_dim, name="style_in")(jnp.mean(s, axis=1)), 0.2)
        st = nn.leaky_relu(nn.Dense(self.style_dim, name="mlp_0")(st), 0.2)
        gb = nn.Dense(2 * C, name="mlp_1")(st)[:, None]
        gamma, beta = gb[..., :C], gb[..., C:]
        return (1.0 + gamma) * instance_norm(x, axes=(1,)) + beta


class BodyPartAttention(nn.Module):
    """Non-local attention per node: content frames (queries) attend to the style frames of the same node."""

    dim: int

    @nn.compact
    def __call__(self, x, s):
        C = x.shape[-1]
        q = nn.Dense(self.dim, name="query")(x)
        k = nn.Dense(self.dim, name="key")(s)
        v = nn.Dense(C, name="value")(s)
        q, k, v = (jnp.swapaxes(a, 1, 2) for a in (q, k, v))  # (B, V, T, ·): batched over nodes
        w = jax.nn.softmax(jnp.einsum("bvtd,bvsd->bvts", q, k) / math.sqrt(self.dim), axis=-1)
        o = jnp.swapaxes(jnp.einsum("bvts,bvsc->bvtc", w, v), 1, 2)
        return x + nn.Dense(C, name="out")(o)


class StyleBlock(nn.Module):
    """Motion Puzzle's body-part style block (BPStyleNet); ``residual`` adds the input (ResBPStyleNet)."""

    features: int
    kernel: int
    A: object
    style_dim: int
    attention_dim: int
    residual: bool = False

    @nn.compact
    def __call__(self, x, s):
        h = AdaIN(self.style_dim, name="adain")(x, s)
        h = nn.leaky_relu(h, 0.2)
        h = GraphConv(self.features, self.A, name="gcn_0")(h)
        h = temporal_conv(h, self.features, self.kernel, "tcn_0")
        h = BodyPartAttention(self.attention_dim, name="attention")(h, s)
        h = nn.leaky_relu(h, 0.2)
        h = GraphConv(self.features, self.A, name="gcn_1")(h)
        h = temporal_conv(h, self.features, self.kernel, "tcn_1")
        return x + h if self.residual else h


class Generator(nn.Module):
    """``style(x)``, ``contact(x)``, ``trajectory(h)`` give the codes; ``generate(z_s, z_ct, z_tj, frames)``
    gives ``(H, z)``; ``__call__(x_s, x_ct, h)`` chains them.

    ``x``: the graph encoders' input, ``(B, T, J, 12)`` features with the hip hidden and normalised
    (see :func:`jaxcontact.transfer.hide_root`); ``h``: the manifold's normalised hip ``(B, T, 3)``."""

    cfg: GeneratorConfig
    graph: GraphLevels

    def setup(self):
        c = self.cfg
        self.style_encoder = GraphEncoder(c, self.graph, norm=False)
        self.contact_encoder = GraphEncoder(c, self.graph, norm=True)
        self.trajectory_cnn = TrajectoryCNN(c)
        self.fuse_tj = nn.Dense(c.channels[3])
        self.fuse = nn.Dense(c.channels[3])
        ch, k, A = c.channels, c.kernels, self.graph.A
        self.dec_bottleneck = StyleBlock(ch[3], k[3], A(2), c.style_dim, c.attention_dim, residual=True)
        self.dec_parts = StyleBlock(ch[2], k[2], A(2), c.style_dim, c.attention_dim)
        self.dec_mids = StyleBlock(ch[1], k[1], A(1), c.style_dim, c.attention_dim)
        self.dec_joints = StyleBlock(ch[0], k[0], A(0), c.style_dim, c.attention_dim)
        self.to_width = nn.Dense(c.width)
        self.tokens = self.param("latent_tokens", nn.initializers.normal(0.02), (c.latent_tokens, c.width))
        self.blocks = [Block(c, cross=False) for _ in range(c.layers)]
        self.hip_head = nn.Dense(3)
        self.z_head = nn.Dense(c.latent_width)

    def style(self, x):
        return self.style_encoder(x)

    def contact(self, x):
        return self.contact_encoder(x)[3]

    def trajectory(self, h):
        return self.trajectory_cnn(h)

    def generate(self, z_s, z_ct, z_tj, *, hip_base=None, deterministic=True):
        c = self.cfg
        check_generate(c, hip_base, z_ct)
        B, T4, P, _ = z_ct.shape
        T = 4 * T4
        tj = jax.image.resize(z_tj, (B, T4, z_tj.shape[-1]), "linear")
        tj = jnp.broadcast_to(self.fuse_tj(tj)[:, :, None, :], (B, T4, P, c.channels[3]))
        x = self.fuse(jnp.concatenate([z_ct, tj], axis=-1))
        l1, l2, l3, l4 = z_s
        x = self.dec_bottleneck(x, l4)
        x = self.dec_parts(x, l3)
        x = upsample_time(pool_nodes(x, self.graph.U(1)))
        x = self.dec_mids(x, l2)
        x = upsample_time(pool_nodes(x, self.graph.U(0)))
        x = self.dec_joints(x, l1)
        f = self.to_width(x.reshape(B, T, -1))
        f = f + jnp.asarray(sinusoidal_positions(T, c.width), f.dtype)
        f = jnp.concatenate([f, jnp.broadcast_to(self.tokens, (B,) + self.tokens.shape)], axis=1)
        for blk in self.blocks:
            f = blk(f, deterministic=deterministic)
        H = self.hip_head(f[:, :T])
        return (H + hip_base if c.hip_residual else H), self.z_head(f[:, T:])

    def __call__(self, x_s, x_ct, h, *, deterministic=True):
        return self.generate(self.style(x_s), self.contact(x_ct), self.trajectory(h), hip_base=h,
                             deterministic=deterministic)
