"""Skeleton-specific facts, in one place: which joints are the feet, hips, shoulders, hands and head,
the file unit, and how to recognise each skeleton from its joint names.

Units were checked by measurement on the shared clips: thigh + shin length is 80.1 cm (Bandai),
86.96 cm (100STYLE) and 14.65 CMU units (Xia/CMU, so 82.7 cm at 5.644 cm per unit); the head joint
stands 131.6 cm, 157.5 cm and 24.2 units (136.7 cm) above the lowest foot joint.
"""

from __future__ import annotations

import dataclasses

from .skeleton import Skeleton

__all__ = ["SkeletonProfile", "PROFILES", "detect_profile", "get_profile", "MOTION_PUZZLE_CMU_JOINTS"]


@dataclasses.dataclass(frozen=True)
class SkeletonProfile:
    """Named joints and units of one skeleton family.

    Attributes:
        name: short name (``bandai``, ``cmu``, ``100style``).
        root: the joint that is the character's root (the hip); joints above it are folded away.
        scale: centimetres per file unit.
        feet: ``((left ankle, left toe), (right ankle, right toe))``.
        hips: ``(left, right)`` upper-leg joints, for the facing direction.
        shoulders: ``(left, right)`` upper-arm joints, for the facing direction.
        hands: ``(left, right)``; head: the head joint.
    """

    name: str
    root: str
    scale: float
    feet: tuple[tuple[str, str], tuple[str, str]]
    hips: tuple[str, str]
    shoulders: tuple[str, str]
    hands: tuple[str, str]
    head: str

    @property
    def foot_joints(self) -> tuple[str, ...]:
        """``(left ankle, left toe, right ankle, right toe)``."""
        return self.feet[0] + self.feet[1]

    def foot_indices(self, skeleton: Skeleton) -> tuple[int, int, int, int]:
        """Indices of :attr:`foot_joints` in ``skeleton`` (``KeyError`` naming a missing joint)."""
        return tuple(skeleton.index(n) for n in self.foot_joints)

    def required_joints(self) -> tuple[str, ...]:
        return (self.root,) + self.foot_joints + self.hips + self.shoulders + self.hands + (self.head,)

    def missing(self, skeleton: Skeleton) -> list[str]:
        return [n for n in self.required_joints() if n not in skeleton.names]


PROFILES = {
    "bandai": SkeletonProfile(
        name="bandai", root="Hips", scale=1.0,
        feet=(("Foot_L", "Toes_L"), ("Foot_R", "Toes_R")),
        hips=("UpperLeg_L", "UpperLeg_R"), shoulders=("UpperArm_L", "UpperArm_R"),
        hands=("Hand_L", "Hand_R"), head="Head",
    ),
    "cmu": SkeletonProfile(
        name="cmu", root="Hips", scale=5.644,
        feet=(("LeftFoot", "LeftToeBase"), ("RightFoot", "RightToeBase")),
        hips=("LeftUpLeg", "RightUpLeg"), shoulders=("LeftArm", "RightArm"),
        hands=("LeftHand", "RightHand"), head="Head",
    ),
    "100style": SkeletonProfile(
        name="100style", root="Hips", scale=1.0,
        feet=(("LeftAnkle", "LeftToe"), ("RightAnkle", "RightToe")),
        hips=("LeftHip", "RightHip"), shoulders=("LeftShoulder", "RightShoulder"),
        hands=("LeftWrist", "RightWrist"), head="Head",
    ),
}

# Motion Puzzle's 21-joint subset of the 31-joint CMU skeleton.
MOTION_PUZZLE_CMU_JOINTS = (
    "Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot",
    "RightToeBase", "Spine", "Spine1", "Neck1", "Head", "LeftArm", "LeftForeArm", "LeftHand",
    "LeftHandIndex1", "RightArm", "RightForeArm", "RightHand", "RightHandIndex1",
)


def get_profile(name: str) -> SkeletonProfile:
    """The profile of a skeleton family by name (``bandai``, ``cmu``, ``100style``); a ``ValueError`` lists them otherwise."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown skeleton profile {name!r}; known: {sorted(PROFILES)}") from None


def detect_profile(skeleton: Skeleton, source: str = "skeleton") -> SkeletonProfile:
    """The profile whose named joints all exist in ``skeleton`` (a clear error when none fits)."""
    fits = [p for p in PROFILES.values() if not p.missing(skeleton)]
    if len(fits) == 1:
        return fits[0]
    if not fits:
        near = min(PROFILES.values(), key=lambda p: len(p.missing(skeleton)))
        raise ValueError(
            f"{source}: unknown skeleton ({len(skeleton.names)} joints); closest is {near.name!r}, "
            f"missing {near.missing(skeleton)}. Pass the dataset name explicitly or add a profile."
        )
    raise ValueError(f"{source}: skeleton matches several profiles: {[p.name for p in fits]}")
