"""Foot-contact labels (supplement Eq. 2); contact events are in :mod:`jaxcontact.metrics`.

A foot joint is in contact at frame i when its squared displacement to frame i+1 is below ``eps_v``
(cm² per 30 fps frame) and its height above its own rest height is below ``eps_h`` (cm). A leg is in
contact when its ankle or its toe is. Output: one channel per leg, left first.

The rest height of each foot joint is the soft minimum of its height over the clip (after the floor
shift). The paper's literal rule measures absolute height (ε_H = 10 cm) with ε_v = 0.02; the Bandai ankle
joint never comes within 10 cm of the floor and ε_v = 0.02 cm² (0.14 cm per frame) keeps only about a
third of each walking cycle as stance, so the defaults below were chosen by measurement on the shared
walks (see ``docs/contacts.md`` and ``experiments/contact_thresholds.py``) and are used for every dataset.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp

from .features import FLOOR_SOFTNESS, next_diff, soft_min

__all__ = ["EPS_V", "EPS_H", "PAPER_EPS_V", "PAPER_EPS_H", "foot_contacts", "feature_contacts", "foot_rest_heights",
           "contacts_from_rest"]

EPS_V = 1.0  # cm² per frame at 30 fps (1 cm/frame = 30 cm/s)
EPS_H = 5.0  # cm above the joint's rest height
PAPER_EPS_V = 0.02
PAPER_EPS_H = 10.0


@partial(jax.jit, static_argnames=("feet", "relative"))
def foot_contacts(positions, feet, eps_v=EPS_V, eps_h=EPS_H, relative: bool = True, length=None):
    """Per-leg contact labels.

    Args:
        positions: ``(..., F, J, 3)`` global joint positions in cm with the floor at y = 0, 30 fps.
        feet: static ``(left ankle, left toe, right ankle, right toe)`` joint indices.
        eps_v: squared per-frame displacement threshold (cm²).
        eps_h: height threshold (cm); above the joint's rest height when ``relative``, else absolute.
        length: optional ``(...)`` valid frame counts of end-padded clips (see ``jaxcontact.core.batching.pad_frames``).

    Returns:
        ``(..., F, 2)`` booleans, left leg first.
    """
    p = jnp.asarray(positions)[..., jnp.asarray(feet), :]  # (..., F, 4, 3)
    d = next_diff(p, axis=-3, length=length)
    return _legs(jnp.sum(d * d, axis=-1), p[..., 1], eps_v, eps_h, relative, length)


def foot_rest_heights(positions, feet):
    """``(4,)`` each foot joint's rest height, the soft minimum over the frames of ``positions (F, J, 3)`` that
    :func:`foot_contacts` measures heights from."""
    h = jnp.asarray(positions)[:, jnp.asarray(feet), 1]
    return soft_min(h.T, FLOOR_SOFTNESS, axis=-1)


def contacts_from_rest(positions, feet, rest, eps_v=EPS_V, eps_h=EPS_H):
    """The rule of :func:`foot_contacts` with each foot joint's height measured from ``rest (4,)`` given (another
    clip's :func:`rest_heights`, in the same world) instead of its own soft minimum: ``(F, 2)`` booleans. An edited
    animation judged from its input's rest heights cannot have a foot lifted by pushing it through the floor on
    another frame, which lowers its own rest height and so raises every other frame."""
    p = jnp.asarray(positions)[:, jnp.asarray(feet), :]
    d = next_diff(p, axis=-3)
    return _legs(jnp.sum(d * d, axis=-1), p[..., 1] - jnp.asarray(rest, p.dtype), eps_v, eps_h, relative=False)


def _legs(sq, h, eps_v, eps_h, relative=True, length=None):
    """Eq. 2 on per-joint squared displacements and heights ``(..., F, 4)``, then ankle OR toe per leg."""
    if relative:
        L = None if length is None else jnp.asarray(length)[..., None]
        h = h - soft_min(jnp.moveaxis(h, -2, -1), FLOOR_SOFTNESS, axis=-1, length=L)[..., None, :]
    c = (sq < eps_v) & (h < eps_h)
    return jnp.stack([c[..., 0] | c[..., 1], c[..., 2] | c[..., 3]], axis=-1)


@partial(jax.jit, static_argnames=("feet",))
def feature_contacts(features, feet, eps_v=EPS_V, eps_h=EPS_H):
    """The same rule read straight off the representation ``(..., F, J, 12)``, without reconstruction:
    the squared displacement is ``|v|²`` (features 3:6, the world displacement in the root frame) and the
    height is ``p_y`` (feature 1, the floor is y = 0) above its soft-min rest height. Network outputs
    judged this way show what a decoder predicts before reconstruction adds its own error.
    """
    f = jnp.asarray(features)[..., jnp.asarray(feet), :]  # (..., F, 4, 12)
    return _legs(jnp.sum(f[..., 3:6] ** 2, axis=-1), f[..., 1], eps_v, eps_h)
