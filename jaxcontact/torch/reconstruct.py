"""The reconstruction of an animation from the 12·J features and the hip signal, in torch:
:func:`jaxcontact.representation.reconstruct.decode` (its three modes and the rules' integration) run
on torch tensors, with the quaternion, FK and bone-length functions it needs. They are the JAX side's own,
written once over the array API (:mod:`jaxcontact.core.xp`), so a torch user compares joint positions, not
only features, with the JAX side, and a change to the reconstruction is made once.

    from jaxcontact.torch import animation_module
    animate = animation_module(jaxcontact.load_manifold())      # the manifold's skeleton and inference rules
    local_rotations, root, positions = animate(features, hip)  # (B, T, J, 12), (B, T, 3): physical, in cm

Quaternions are ``(w, x, y, z)``, y is up, as in :mod:`jaxcontact.core.rotations`.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..core import rotations as _rot
from ..core.rules import InferenceRules
from ..core.skeleton import forward_kinematics_arrays, global_to_local_arrays
from ..core.xp import namespace
from ..representation.reconstruct import correct_bone_lengths as _correct_bone_lengths
from ..representation.reconstruct import decode_arrays

__all__ = ["Animation", "animation_module", "decode", "forward_kinematics", "global_to_local", "correct_bone_lengths",
           "quat_mul", "quat_rotate", "quat_from_2axis", "quat_between", "unroll"]

# the shared quaternion functions, under the names this module has always given them
quat_mul, quat_rotate, quat_from_2axis, quat_between = _rot.mul, _rot.rotate, _rot.from_2axis, _rot.between


def unroll(q, dim: int = 0):
    """Signs flipped along ``dim`` (time) so consecutive quaternions lie in one hemisphere; the first frame
    keeps its sign (:func:`jaxcontact.core.rotations.unroll`)."""
    return _rot.unroll(q, axis=dim)


def forward_kinematics(parents, local_rotations, local_translations):
    """Local joint transforms ``(..., J, 4)``, ``(..., J, 3)`` → ``(global rotations, global positions)``,
    one level of the tree at a time (``jaxcontact.forward_kinematics``)."""
    return forward_kinematics_arrays(tuple(parents), local_rotations, local_translations,
                                     namespace(local_rotations, local_translations))


def global_to_local(parents, global_rotations, global_positions):
    """The inverse of :func:`forward_kinematics`: ``(local rotations, local translations)``."""
    return global_to_local_arrays(tuple(parents), global_rotations, global_positions,
                                  namespace(global_rotations, global_positions))


def correct_bone_lengths(positions, parents, lengths):
    """Supplement Eq. 1, root outwards: p_i ← p'_parent + b_i · normalise(p_i − p'_parent)."""
    return _correct_bone_lengths(positions, tuple(parents), lengths)


def _check_rules(rules) -> None:
    if not isinstance(rules, InferenceRules):
        raise TypeError(f"rules must be an InferenceRules, got {type(rules).__name__}")


def decode(features, hip, offsets, start_pos=None, start_yaw=None, *, parents, main_child,
           rules: InferenceRules = InferenceRules()):
    """Physical features ``(..., T, J, 12)`` and hip ``(..., T, 3)`` → ``(local rotations (..., T, J, 4), root
    positions (..., T, 3), global positions (..., T, J, 3))``: :func:`jaxcontact.representation.reconstruct.decode`
    by ``rules`` (an :class:`~jaxcontact.InferenceRules`: its mode, rotation, position or velocity, and how the
    velocity mode integrates, :meth:`~jaxcontact.InferenceRules.integrate_steps`). ``offsets (J, 3)`` in cm; ``main_child`` as :func:`jaxcontact.core.bodyparts.main_children` gives it."""
    _check_rules(rules)
    offsets = torch.as_tensor(offsets, dtype=features.dtype, device=features.device)
    return decode_arrays(features, hip, offsets, start_pos, start_yaw, parents=tuple(parents),
                         main_child=tuple(main_child), rules=rules)


class Animation(nn.Module):
    """:func:`decode` on one skeleton by one :class:`~jaxcontact.InferenceRules` (its reconstruction):
    ``forward(features, hip, start_pos=None, start_yaw=None)`` → ``(local rotations, root positions, global
    positions)``, physical features and hip."""

    def __init__(self, offsets, parents, main_child, rules: InferenceRules = InferenceRules()):
        super().__init__()
        _check_rules(rules)
        self.register_buffer("offsets", torch.as_tensor(np.asarray(offsets, np.float64)))  # cast to the inputs' dtype
        self.parents, self.main_child = tuple(int(p) for p in parents), tuple(int(c) for c in main_child)
        self.rules = InferenceRules(**rules.reconstruction())

    def forward(self, features, hip, start_pos=None, start_yaw=None):
        return decode(features, hip, self.offsets, start_pos, start_yaw, parents=self.parents,
                      main_child=self.main_child, rules=self.rules)


def animation_module(manifold, rules: InferenceRules | None = None, dtype=torch.float32) -> Animation:
    """:class:`Animation` on a :class:`~jaxcontact.manifold.ManifoldModel`'s skeleton, by its own rules unless
    ``rules`` are given (what :func:`jaxcontact.manifold.animate` computes)."""
    return Animation(np.asarray(manifold.skeleton.offsets), manifold.skeleton.parents, manifold.main_children(),
                     manifold.rules if rules is None else rules).to(dtype)
