"""The named joints the representation uses (feet, hips, shoulders, hands, head) and the unit, per skeleton
family. The families themselves are data (``jaxcontact/data/skeletons/*.json``, read by
:mod:`jaxcontact.core.skeleton_map`, which also recognises a file's family and unit).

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


def _family_profile(family) -> SkeletonProfile:
    from .skeleton_map import UNITS

    j = dict(family.joints)
    return SkeletonProfile(name=family.name, root=j["root"], scale=UNITS[family.unit],
                           feet=((j["foot_l"], j["toe_l"]), (j["foot_r"], j["toe_r"])),
                           hips=(j["thigh_l"], j["thigh_r"]), shoulders=(j["upper_arm_l"], j["upper_arm_r"]),
                           hands=(j["hand_l"], j["hand_r"]), head=j["head"])


def _profiles() -> dict[str, SkeletonProfile]:
    from .skeleton_map import skeleton_families

    return {name: _family_profile(f) for name, f in skeleton_families().items()}


# every skeleton family of jaxcontact/data/skeletons, in the unit its own data is stored in (a file's
# unit is inferred from its body by detect_profile)
PROFILES = _profiles()

# Motion Puzzle's 21-joint subset of the 31-joint CMU skeleton.
MOTION_PUZZLE_CMU_JOINTS = (
    "Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot",
    "RightToeBase", "Spine", "Spine1", "Neck1", "Head", "LeftArm", "LeftForeArm", "LeftHand",
    "LeftHandIndex1", "RightArm", "RightForeArm", "RightHand", "RightHandIndex1",
)


def get_profile(name: str) -> SkeletonProfile:
    """The profile of a skeleton family by name (``bandai``, ``cmu``, ``100style``, ``mixamo``, ``smpl``) in the
    unit its data is stored in; a ``ValueError`` lists them otherwise."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown skeleton profile {name!r}; known: {sorted(PROFILES)}") from None


def detect_profile(skeleton: Skeleton, source: str = "skeleton", *, mapping=None, units=None, scale=None) -> SkeletonProfile:
    """The profile of ``skeleton``: its joints matched by name and hierarchy against every skeleton family
    and its unit inferred from its body (:func:`~jaxcontact.core.skeleton_map.match_skeleton`; ``mapping``,
    ``units`` and ``scale`` override). A clear error names the joints that cannot be mapped."""
    from .skeleton_map import match_skeleton

    return match_skeleton(skeleton, mapping=mapping, units=units, scale=scale, source=source).profile()
