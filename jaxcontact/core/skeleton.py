"""Skeletons and forward kinematics.

A :class:`Skeleton` is a pytree whose *static* part (joint names, parent indices, end sites) is hashable
and travels as auxiliary data, so a jitted function sees a new skeleton as a new static argument, while
the bone offsets are ordinary array data (differentiable, shardable).

Forward kinematics runs level by level over the depth of the tree: all joints at depth d are computed
in one vectorised step from their parents at depth d - 1.
"""

from __future__ import annotations

import dataclasses
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from . import rotations as rot
from .xp import asarray as _asarray
from .xp import set_rows

__all__ = ["Skeleton", "forward_kinematics", "forward_kinematics_loop", "global_to_local", "tree_levels"]


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Skeleton:
    """Joint hierarchy.

    Attributes:
        names: joint names, parents before children (static).
        parents: parent index of every joint, ``-1`` for the root (static).
        offsets: ``(J, 3)`` rest offset of every joint from its parent, in file units.
        end_sites: ``((joint_index, (x, y, z)), ...)``: BVH end sites, kept for writing (static).
    """

    names: tuple[str, ...] = dataclasses.field(metadata=dict(static=True))
    parents: tuple[int, ...] = dataclasses.field(metadata=dict(static=True))
    offsets: jax.Array | np.ndarray
    end_sites: tuple[tuple[int, tuple[float, float, float]], ...] = dataclasses.field(
        default=(), metadata=dict(static=True)
    )

    def __post_init__(self):
        if len(self.names) != len(self.parents):
            raise ValueError(f"{len(self.names)} joint names but {len(self.parents)} parents")
        if len(set(self.names)) != len(self.names):
            dup = sorted({n for n in self.names if self.names.count(n) > 1})
            raise ValueError(f"duplicate joint names: {dup}")
        for j, p in enumerate(self.parents):
            if not (-1 <= p < j):
                raise ValueError(
                    f"joint {j} ({self.names[j]!r}) has parent {p}; parents must come before children"
                )
        if sum(p == -1 for p in self.parents) != 1 or self.parents[0] != -1:
            raise ValueError("a skeleton has exactly one root, at index 0")
        shape = getattr(self.offsets, "shape", None)
        if shape is not None and tuple(shape) != (len(self.names), 3):
            raise ValueError(f"offsets must have shape ({len(self.names)}, 3), got {tuple(shape)}")

    @property
    def num_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of a joint by name (``KeyError`` listing the joints when absent)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint named {name!r}; joints are {list(self.names)}") from None

    def children(self, j: int) -> tuple[int, ...]:
        return tuple(i for i, p in enumerate(self.parents) if p == j)

    def depth(self) -> tuple[int, ...]:
        d = []
        for p in self.parents:
            d.append(0 if p < 0 else d[p] + 1)
        return tuple(d)

    def bone_lengths(self):
        """``(J,)`` length of each joint's offset (the root's included)."""
        return jnp.linalg.norm(jnp.asarray(self.offsets), axis=-1)

    def subset(self, keep) -> "Skeleton":
        """The skeleton restricted to the joints in ``keep`` (indices, sorted, the root's
        descendants closed under parents). A dropped joint's children are re-parented to its nearest
        kept ancestor; their offsets are *not* changed, so callers must only drop joints whose rest
        transform is the identity (for example a static BVH root above the real root)."""
        keep = sorted(keep)
        remap = {old: new for new, old in enumerate(keep)}
        parents = []
        for j in keep:
            p = self.parents[j]
            while p >= 0 and p not in remap:
                p = self.parents[p]
            parents.append(remap.get(p, -1))
        ends = tuple((remap[j], off) for j, off in self.end_sites if j in remap)
        return Skeleton(
            names=tuple(self.names[j] for j in keep),
            parents=tuple(parents),
            offsets=np.asarray(self.offsets)[keep],
            end_sites=ends,
        )


class _Level(NamedTuple):
    joints: tuple[int, ...]
    parents: tuple[int, ...]


def tree_levels(parents: tuple[int, ...]) -> tuple[_Level, ...]:
    """Group the joints by depth: one ``(joints, their parents)`` pair per level below the root."""
    depth: list[int] = []
    for p in parents:
        depth.append(0 if p < 0 else depth[p] + 1)
    levels = []
    for d in range(1, max(depth, default=0) + 1):
        js = tuple(j for j, dj in enumerate(depth) if dj == d)
        levels.append(_Level(js, tuple(parents[j] for j in js)))
    return tuple(levels)


def forward_kinematics_arrays(parents: tuple[int, ...], q, t, xp):
    """:func:`forward_kinematics` in any namespace ``xp`` (:mod:`jaxcontact.core.xp`): one level of the tree
    at a time."""
    lead = tuple(np.broadcast_shapes(tuple(q.shape[:-2]), tuple(t.shape[:-2])))
    q = xp.broadcast_to(q, lead + tuple(q.shape[-2:]))
    t = xp.broadcast_to(t, lead + tuple(t.shape[-2:]))
    if q.shape[-2] != len(parents) or t.shape[-2] != len(parents):
        raise ValueError(
            f"skeleton has {len(parents)} joints; rotations {tuple(q.shape)}, translations {tuple(t.shape)}"
        )
    gq, gp = q, t
    for level in tree_levels(parents):
        js, ps = list(level.joints), list(level.parents)
        pq = gq[..., ps, :]
        gp = set_rows(gp, js, gp[..., ps, :] + rot.rotate(pq, t[..., js, :]), xp)
        gq = set_rows(gq, js, rot.mul(pq, q[..., js, :]), xp)
    return gq, gp


def global_to_local_arrays(parents: tuple[int, ...], gq, gp, xp):
    """:func:`global_to_local` in any namespace ``xp``."""
    par = [max(p, 0) for p in parents]
    is_root = _asarray(xp, np.asarray([p < 0 for p in parents])[:, None])
    pq = gq[..., par, :]
    lq = xp.where(is_root, gq, rot.inv_mul(pq, gq))
    lt = xp.where(is_root, gp, rot.inv_rotate(pq, gp - gp[..., par, :]))
    return lq, lt


@partial(jax.jit, static_argnames=("parents",))
def forward_kinematics(parents: tuple[int, ...], local_rotations, local_translations):
    """Local joint transforms → global ones.

    Args:
        parents: static tuple of parent indices (``-1`` for the root; parents before children).
        local_rotations: ``(..., J, 4)`` unit quaternions, each joint relative to its parent.
        local_translations: ``(..., J, 3)`` each joint's position in its parent's frame (the bone
            offset, or the animated position channels); the root's is its global position.

    Returns:
        ``(global_rotations (..., J, 4), global_positions (..., J, 3))``.
    """
    return forward_kinematics_arrays(parents, jnp.asarray(local_rotations), jnp.asarray(local_translations), jnp)


def forward_kinematics_loop(parents, local_rotations, local_translations):
    """Reference FK: one joint at a time, in index order (same contract as ``forward_kinematics``)."""
    q = jnp.asarray(local_rotations)
    t = jnp.asarray(local_translations)
    gq = [None] * len(parents)
    gp = [None] * len(parents)
    for j, p in enumerate(parents):
        if p < 0:
            gq[j], gp[j] = q[..., j, :], t[..., j, :]
        else:
            gq[j] = rot.mul(gq[p], q[..., j, :])
            gp[j] = gp[p] + rot.rotate(gq[p], t[..., j, :])
    return jnp.stack(gq, axis=-2), jnp.stack(gp, axis=-2)


@partial(jax.jit, static_argnames=("parents",))
def global_to_local(parents: tuple[int, ...], global_rotations, global_positions):
    """Inverse of :func:`forward_kinematics`: global transforms → (local rotations, local translations)."""
    return global_to_local_arrays(parents, jnp.asarray(global_rotations), jnp.asarray(global_positions), jnp)
