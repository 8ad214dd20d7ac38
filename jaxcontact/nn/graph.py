"""Spatio-temporal graph convolution on the skeleton's own graph (after ST-GCN and Motion Puzzle).

Arrays are channels-last: ``(B, T, V, C)`` with V the nodes of one level (joints, mid nodes or body
parts). The static graph of a skeleton is a :class:`GraphLevels`: adjacency of each level split by hop
distance (ST-GCN's "distance" partition) and the pooling / unpooling matrices between levels. Coarser
levels take their edges from the finer one: two coarse nodes are adjacent when a fine node of one is
adjacent to (or is) a fine node of the other.
"""

from __future__ import annotations

import dataclasses

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np

from ..core.bodyparts import BodyGraph

__all__ = ["GraphLevels", "graph_levels", "hop_distance", "distance_partition", "STGCNBlock", "TemporalConv", "temporal_conv",
           "instance_norm", "pool_nodes", "pool_time", "upsample_time"]


def hop_distance(adjacency: np.ndarray, max_hop: int) -> np.ndarray:
    """Shortest-path hop counts ``(V, V)`` up to ``max_hop`` (``inf`` beyond) of a 0/1 adjacency."""
    V = len(adjacency)
    a = (np.asarray(adjacency) > 0) | np.eye(V, dtype=bool)
    dist = np.full((V, V), np.inf)
    reach = np.eye(V, dtype=bool)
    dist[reach] = 0
    for d in range(1, max_hop + 1):
        reach = (reach.astype(int) @ a.astype(int)) > 0
        dist[reach & np.isinf(dist)] = d
    return dist


def distance_partition(adjacency: np.ndarray, max_hop: int) -> np.ndarray:
    """ST-GCN's distance partition ``(max_hop + 1, V, V)``: ``A_k[i, j] = [hop(i, j) = k] / deg(j)`` with
    ``deg(j)`` the number of nodes within ``max_hop`` of j (so each column of ``Σ_k A_k`` sums to one)."""
    dist = hop_distance(adjacency, max_hop)
    within = np.isfinite(dist)
    deg = within.sum(axis=0).astype(np.float64)
    return np.stack([(dist == k) / deg[None, :] for k in range(max_hop + 1)]).astype(np.float32)


@dataclasses.dataclass(frozen=True)
class GraphLevels:
    """Static (hashable) graph of one skeleton at three levels: joints, mid nodes, body parts.

    ``adjacency[l]``: ``(K_l, V_l, V_l)`` distance partitions as nested tuples; ``pool[l]``: ``(V_l,
    V_{l+1})`` averaging from level l to l + 1; ``unpool[l]``: ``(V_{l+1}, V_l)``, each fine node the mean
    of the coarse nodes it belongs to."""

    adjacency: tuple
    pool: tuple
    unpool: tuple

    def A(self, level: int) -> np.ndarray:
        return np.asarray(self.adjacency[level], np.float32)

    def P(self, level: int) -> np.ndarray:
        return np.asarray(self.pool[level], np.float32)

    def U(self, level: int) -> np.ndarray:
        return np.asarray(self.unpool[level], np.float32)

    @property
    def sizes(self) -> tuple[int, int, int]:
        return tuple(len(a[0]) for a in self.adjacency)


def _as_tuple(a: np.ndarray):
    return tuple(_as_tuple(x) for x in a) if a.ndim > 1 else tuple(float(v) for v in a)


def graph_levels(parents: tuple[int, ...], graph: BodyGraph, max_hops=(2, 1, 1)) -> GraphLevels:
    """The three levels of a skeleton (``parents``) and its :class:`~jaxcontact.core.bodyparts.BodyGraph`."""
    J = len(parents)
    joint = np.zeros((J, J))
    for j, p in enumerate(parents):
        if p >= 0:
            joint[j, p] = joint[p, j] = 1
    m1 = np.zeros((J, len(graph.mids)))
    for g, members in enumerate(graph.mids):
        m1[list(members), g] = 1
    m2 = np.zeros((len(graph.mids), len(graph.part_mids)))
    for g, members in enumerate(graph.part_mids):
        m2[list(members), g] = 1

    def coarse(adj, member):
        a = member.T @ (adj + np.eye(len(adj))) @ member
        a = (a > 0).astype(float)
        np.fill_diagonal(a, 0)
        return a

    mid = coarse(joint, m1)
    part = coarse(mid, m2)
    adjs = [distance_partition(a, h) for a, h in zip((joint, mid, part), max_hops)]
    pools = [m / m.sum(axis=0, keepdims=True) for m in (m1, m2)]
    unpools = [(m / m.sum(axis=1, keepdims=True)).T for m in (m1, m2)]
    return GraphLevels(tuple(_as_tuple(a) for a in adjs), tuple(_as_tuple(p) for p in pools),
                       tuple(_as_tuple(u) for u in unpools))


def instance_norm(x, eps: float = 1e-5, axes=(1, 2)):
    """Instance normalisation without affine parameters over ``axes`` (time and nodes by default)."""
    mean = jnp.mean(x, axis=axes, keepdims=True)
    var = jnp.var(x, axis=axes, keepdims=True)
    return (x - mean) / jnp.sqrt(var + eps)


def pool_nodes(x, P):
    """``(B, T, V, C)`` averaged onto the coarser level with ``P (V, W)`` (or spread back with an unpooling matrix)."""
    return jnp.einsum("btvc,vw->btwc", x, jnp.asarray(P, x.dtype))


def pool_time(x, factor: int = 2):
    """Average-pool the time axis (axis 1) by ``factor`` (a remainder is dropped)."""
    B, T = x.shape[:2]
    T2 = T // factor
    return x[:, : T2 * factor].reshape((B, T2, factor) + x.shape[2:]).mean(axis=2)


def upsample_time(x, factor: int = 2):
    """Nearest-neighbour upsampling of the time axis (axis 1)."""
    return jnp.repeat(x, factor, axis=1)


class TemporalConv(nn.Module):
    """A ``kernel × 1`` convolution over time, no padding: ``(B, T, V, C) -> (B, T - kernel + 1, V, features)``.

    Its parameters are ``flax.linen.Conv``'s with kernel size ``(kernel, 1)`` (``kernel (kernel, 1, C,
    features)``, ``bias``, the same initialisers), so files saved from that layer load here; it computes the
    same convolution as a one-dimensional one over time with the nodes moved into the batch, because XLA's
    CPU backend differentiates the ``(kernel, 1)`` two-dimensional form about seven times more slowly (batch
    16, 64 frames, 21 nodes, 32 channels, kernel 7 on a 2-core CPU: 71 ms against 9.5 ms for the value and
    both gradients; the ``cpu`` generator's training step in ``benchmarks/transfer.py``: 1.73 → 1.34 s)."""

    features: int
    kernel: int

    @nn.compact
    def __call__(self, x):
        B, T, V, C = x.shape
        w = self.param("kernel", nn.initializers.lecun_normal(), (self.kernel, 1, C, self.features))
        b = self.param("bias", nn.initializers.zeros_init(), (self.features,))
        x, w, b = nn.dtypes.promote_dtype(x, w, b)
        y = jnp.transpose(x, (0, 2, 1, 3)).reshape(B * V, T, C)
        y = jax.lax.conv_general_dilated(y, w[:, 0], (1,), "VALID", dimension_numbers=("NWC", "WIO", "NWC"))
        return jnp.transpose(y.reshape(B, V, T - self.kernel + 1, self.features), (0, 2, 1, 3)) + b


def temporal_conv(x, features: int, kernel: int, name: str):
    """A ``kernel × 1`` convolution over time with reflect padding, ``(B, T, V, C) -> (B, T, V, features)``
    (call it inside a compact method: the convolution becomes a submodule ``name`` of that module)."""
    pad = (kernel - 1) // 2
    if pad:
        x = jnp.pad(x, [(0, 0), (pad, kernel - 1 - pad), (0, 0), (0, 0)], mode="reflect")
    return TemporalConv(features, kernel, name=name)(x)


class GraphConv(nn.Module):
    """ST-GCN's spatial convolution: a 1×1 projection to K·C_out channels, then ``Σ_k X_k (A_k ⊙ M_k)``
    with learnable edge importance M (initialised to one).

    With fewer input channels than output channels the sum over the graph comes first and the projection
    after (the same parameters and result, to float rounding): XLA then transposes the narrower tensor. On
    the ``cpu`` generator, whose graph encoders take 12 channels to 16, ``benchmarks/transfer.py`` gave 2.02 s
    per training step instead of 2.29 s (nothing else running)."""

    features: int
    A: np.ndarray  # (K, V, V)

    @nn.compact
    def __call__(self, x):
        A = jnp.asarray(self.A, x.dtype)
        K, F, C = A.shape[0], self.features, x.shape[-1]
        m = self.param("edge_importance", nn.initializers.ones, A.shape)
        kernel, bias = _Projection(K * F, name="proj")(C)
        Am = A * m
        if C < F:  # narrower input: sum over the graph first (XLA transposes the smaller tensor), then project
            y = jnp.einsum("btvi,kvw->btwki", x, Am)
            return (jnp.einsum("btwki,ikf->btwf", y, kernel.reshape(C, K, F))
                    + jnp.einsum("kvw,kf->wf", Am, bias.reshape(K, F)))
        h = (x @ kernel + bias).reshape(x.shape[:-1] + (K, F))
        return jnp.einsum("btvkc,kvw->btwc", h, Am)


class _Projection(nn.Module):
    """The 1×1 projection's parameters, as ``nn.Dense(features)`` names and initialises them."""

    features: int

    @nn.compact
    def __call__(self, inputs: int):
        kernel = self.param("kernel", nn.initializers.lecun_normal(), (inputs, self.features))
        bias = self.param("bias", nn.initializers.zeros_init(), (self.features,))
        return kernel, bias


class STGCNBlock(nn.Module):
    """[instance norm] → LeakyReLU(0.2) → graph conv → temporal conv (kernel ``kernel``, reflect padding).
    ``residual``: ``x + residual · block(x)`` (needs equal widths)."""

    features: int
    kernel: int
    A: np.ndarray
    norm: bool = False
    residual: float | None = None

    @nn.compact
    def __call__(self, x):
        h = instance_norm(x) if self.norm else x
        h = nn.leaky_relu(h, 0.2)
        h = GraphConv(self.features, self.A, name="gcn")(h)
        h = temporal_conv(h, self.features, self.kernel, "tcn")
        if self.residual is not None:
            return x + self.residual * h
        return h
