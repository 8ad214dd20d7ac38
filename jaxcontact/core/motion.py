"""The animated skeleton: :class:`Motion` (local rotations and translations per frame) and BVH channel names."""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import numpy as np

from . import rotations as rot
from .batching import bucketed
from .skeleton import Skeleton, forward_kinematics

__all__ = ["Motion", "default_channels", "POSITION_CHANNELS", "ROTATION_CHANNELS"]

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Motion:
    """An animated skeleton.

    Attributes:
        skeleton: the joint hierarchy (names, parents, offsets, end sites).
        rotations: ``(F, J, 4)`` local rotations as unit quaternions (w, x, y, z).
        translations: ``(F, J, 3)`` local translations in file units: the joint's offset, unless the
            joint has position channels, in which case the animated values.
        frame_time: seconds per frame (static).
        channels: each joint's BVH channel names in file order (static).
    """

    skeleton: Skeleton
    rotations: np.ndarray
    translations: np.ndarray
    frame_time: float = dataclasses.field(metadata=dict(static=True))
    channels: tuple[tuple[str, ...], ...] = dataclasses.field(metadata=dict(static=True))

    def __post_init__(self):
        J = len(self.skeleton.names)
        for name, arr, width in (("rotations", self.rotations, 4), ("translations", self.translations, 3)):
            shape = getattr(arr, "shape", None)
            if shape is not None and (len(shape) != 3 or shape[1:] != (J, width)):
                raise ValueError(f"Motion.{name} must have shape (F, {J}, {width}), got {tuple(shape)}")
        if len(self.channels) != J:
            raise ValueError(f"Motion.channels has {len(self.channels)} entries for {J} joints")

    @property
    def num_frames(self) -> int:
        return int(self.rotations.shape[0])

    @property
    def num_joints(self) -> int:
        return len(self.skeleton.names)

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return (self.num_frames - 1) * self.frame_time

    def non_finite(self) -> str | None:
        """Where the motion has a NaN or infinite value, in words ("the rotation of joint 'Hips' at frame 3 is
        not finite (2 joint-frames in all)", the first such joint-frame), or None when every value is finite."""
        for name, a in (("rotation", self.rotations), ("translation", self.translations)):
            a = np.asarray(a)
            bad = ~np.isfinite(a).all(-1)
            if bad.any():
                f, j = (int(i[0]) for i in np.nonzero(bad))
                return (f"the {name} of joint {self.skeleton.names[j]!r} at frame {f} is not finite "
                        f"({int(bad.sum())} joint-frames in all)")
        return None

    def rotation_order(self, joint: int) -> str:
        """The Euler order of a joint's rotation channels (``""`` when it has none)."""
        return "".join(c[0] for c in self.channels[joint] if c in ROTATION_CHANNELS)

    def global_transforms(self):
        """``(global rotations (F, J, 4), global positions (F, J, 3))`` by jitted forward kinematics
        (float32 unless x64 is enabled). Frames are padded to a bucket size so clips of different
        lengths share compiled code."""
        return bucketed(partial(forward_kinematics, self.skeleton.parents), self.rotations, self.translations)

    def global_positions(self) -> np.ndarray:
        """``(F, J, 3)`` global joint positions in file units."""
        return self.global_transforms()[1]

    def replace(self, **changes) -> "Motion":
        return dataclasses.replace(self, **changes)

    def frames(self, start: int = 0, stop: int | None = None) -> "Motion":
        """The frames ``start`` to ``stop`` (exclusive; Python slice rules, negative counts from the end) as a
        motion on the same skeleton and frame rate. Raises ``ValueError`` when that leaves no frame."""
        rotations, translations = self.rotations[start:stop], self.translations[start:stop]
        if rotations.shape[0] == 0:
            raise ValueError(f"frames({start}, {stop}) of a {self.num_frames}-frame motion leaves no frame")
        return dataclasses.replace(self, rotations=rotations, translations=translations)


def default_channels(skeleton: Skeleton, order: str = "ZYX") -> tuple[tuple[str, ...], ...]:
    """A conventional layout: 6 channels on the root, 3 rotation channels elsewhere."""
    order = rot.check_order(order)
    rotc = tuple(f"{a}rotation" for a in order)
    return tuple((POSITION_CHANNELS + rotc) if p < 0 else rotc for p in skeleton.parents)
