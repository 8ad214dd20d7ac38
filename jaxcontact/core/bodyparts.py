"""The body-part graph that the style and contact encoders pool over (after Motion Puzzle).

Three levels, derived from the skeleton tree and the profile's named end joints:

* **joints**;
* **mid** nodes: each of the five body-part chains is split in two halves that share their middle joint
  (Motion Puzzle's chain pooling with kernel 3 and stride 2 on a 5-joint chain: ``[0, 1, 2]`` and
  ``[2, 3, 4]``). The chains are root → left toe, root → right toe, root → head, and for each arm its
  attachment joint on the spine → the hand → the end of the hand;
* **parts**: left leg, right leg, spine, left arm, right arm. A limb part pools its two mid nodes and
  the spine's first mid node (where it attaches); the spine pools its own two.

Joints on no chain (thumbs, extra fingers) join the mid node of their nearest chain ancestor.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .profiles import SkeletonProfile
from .skeleton import Skeleton

__all__ = ["BodyGraph", "PART_NAMES", "body_graph", "main_children"]

PART_NAMES = ("left_leg", "right_leg", "spine", "left_arm", "right_arm")


@dataclasses.dataclass(frozen=True)
class BodyGraph:
    """Static pooling structure (all tuples, hashable).

    Attributes:
        chains: per part, the joint indices of its chain (attachment joint first).
        joint_part: per joint, the index of its body part.
        mids: per mid node, its joint indices (10 nodes: two per part, in ``PART_NAMES`` order).
        part_mids: per part, the mid nodes it pools.
    """

    chains: tuple[tuple[int, ...], ...]
    joint_part: tuple[int, ...]
    mids: tuple[tuple[int, ...], ...]
    part_mids: tuple[tuple[int, ...], ...]

    def joint_to_mid(self) -> np.ndarray:
        """``(J, 10)`` averaging matrix (columns sum to one)."""
        return _average_matrix(self.mids, len(self.joint_part))

    def mid_to_part(self) -> np.ndarray:
        """``(10, 5)`` averaging matrix."""
        return _average_matrix(self.part_mids, len(self.mids))

    def part_joints(self, part: int) -> tuple[int, ...]:
        return tuple(j for j, p in enumerate(self.joint_part) if p == part)


def _average_matrix(groups, n):
    w = np.zeros((n, len(groups)))
    for g, members in enumerate(groups):
        w[list(members), g] = 1.0
    return w / w.sum(axis=0, keepdims=True)


def _path(skel: Skeleton, start: int, end: int) -> list[int]:
    """Joints from ``start`` (exclusive) down to ``end`` (inclusive)."""
    path = []
    j = end
    while j != start:
        if j < 0:
            raise ValueError(f"{skel.names[end]!r} is not below {skel.names[start]!r}")
        path.append(j)
        j = skel.parents[j]
    return path[::-1]


def _extend_to_leaf(skel: Skeleton, j: int) -> list[int]:
    out = []
    while True:
        kids = skel.children(j)
        if not kids:
            return out
        j = kids[0]
        out.append(j)


def body_graph(skel: Skeleton, profile: SkeletonProfile) -> BodyGraph:
    """Derive the graph for a prepared skeleton (root at index 0)."""
    if skel.parents[0] != -1 or skel.names[0] != profile.root:
        raise ValueError(f"expected a prepared skeleton with {profile.root!r} at index 0")
    ix = skel.index
    root = 0
    legs = [[root] + _path(skel, root, ix(toe)) for _, toe in profile.feet]
    spine = [root] + _path(skel, root, ix(profile.head))
    spine_set = set(spine)
    arms = []
    for hand in profile.hands:
        chain = _path(skel, root, ix(hand))
        attach = max((k for k, j in enumerate(chain) if j in spine_set), default=-1)
        arm = ([chain[attach]] if attach >= 0 else [root]) + chain[attach + 1 :] + _extend_to_leaf(skel, ix(hand))
        arms.append(arm)
    chains = (legs[0], legs[1], spine, arms[0], arms[1])
    # parts and mid nodes of the chain joints (the shared attachment joint belongs to the spine)
    joint_part = [-1] * len(skel.names)
    joint_mid = [-1] * len(skel.names)
    mids = []
    for p, chain in enumerate(chains):
        n = len(chain) - 1
        half = max(n // 2, 1)
        first, second = chain[: half + 1], chain[half:]
        for members in (first, second):
            mids.append(list(members))
        for k, j in enumerate(chain):
            if k == 0 and p != 2:
                continue
            if joint_part[j] == -1:
                joint_part[j] = p
                joint_mid[j] = 2 * p + (0 if k <= half else 1)
    # joints on no chain follow their nearest chain ancestor
    for j in range(len(skel.names)):
        if joint_part[j] == -1:
            a = skel.parents[j]
            while joint_part[a] == -1:
                a = skel.parents[a]
            joint_part[j] = joint_part[a]
            joint_mid[j] = joint_mid[a]
            mids[joint_mid[j]].append(j)
    part_mids = ((0, 1, 4), (2, 3, 4), (4, 5), (6, 7, 4), (8, 9, 4))
    return BodyGraph(
        chains=tuple(tuple(c) for c in chains),
        joint_part=tuple(joint_part),
        mids=tuple(tuple(sorted(set(m))) for m in mids),
        part_mids=part_mids,
    )


def main_children(skel: Skeleton, graph: BodyGraph) -> tuple[int, ...]:
    """For each joint, the child that its rotation aims at (``-1`` for leaves): the child on the same
    body-part chain (so the spine for the hips and the neck for the chest), otherwise the child with
    the largest subtree."""
    sizes = [1] * len(skel.names)
    for j in range(len(skel.names) - 1, 0, -1):
        sizes[skel.parents[j]] += sizes[j]
    on_chain = {}
    for chain in graph.chains:
        for a, b in zip(chain[:-1], chain[1:]):
            on_chain.setdefault(a, []).append(b)
    out = []
    for j in range(len(skel.names)):
        kids = skel.children(j)
        if not kids:
            out.append(-1)
            continue
        same = [c for c in on_chain.get(j, []) if graph.joint_part[c] == graph.joint_part[j]]
        out.append(same[0] if same else max(kids, key=lambda c: sizes[c]))
    return tuple(out)
