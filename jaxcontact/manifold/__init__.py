"""The CVAE motion manifold conditioned on the hip signal (main paper §3.2): the trained model as a
pytree and the paper's operations on it as pure functions.

:func:`encode`, :func:`decode`, :func:`sample`, :func:`project` and :func:`animate` take a
:class:`ManifoldModel` and raw arrays (features ``(..., T, 12·J)``, hip ``(..., T, 3)``);
:func:`project_clip` / :func:`sample_clip` handle clips of any length; :func:`load` reads a workdir, a
``.msgpack`` or the bundled default; :func:`train_manifold` and :func:`evaluate_manifold` train and
score it; :data:`CONFIGS` holds the named configurations.
"""

from .clips import decoded_motion, project_clip, sample_clip
from .configs import CONFIGS, ManifoldTrainConfig
from .evaluate import evaluate_manifold
from .losses import foot_contact_error, integrated_velocity_error, manifold_loss, smooth_l1, velocity_self_drift
from .model import (DEFAULT_MANIFOLD, ManifoldModel, animate, decode, encode, flat, load, per_joint, project,
                    sample)

__all__ = [
    "CONFIGS", "DEFAULT_MANIFOLD", "ManifoldModel", "ManifoldTrainConfig", "animate", "decode", "decoded_motion", "encode",
    "evaluate_manifold", "flat", "foot_contact_error", "integrated_velocity_error", "load", "manifold_loss",
    "per_joint", "project", "project_clip", "sample", "sample_clip", "smooth_l1", "train_manifold",
    "velocity_self_drift",
]

# the training side is imported when first asked for: loading and running a model never imports the trainer
# (optax, orbax)
_LAZY = {"train_manifold": ".train"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
