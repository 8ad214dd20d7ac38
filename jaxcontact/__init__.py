"""jaxcontact: decoupled contact for fine-grained motion style transfer (Tang et al. 2024), in JAX.

The package reads as the pipeline, one stage a subpackage:

* :mod:`jaxcontact.core`: quaternions, skeletons and forward kinematics, :class:`Motion`, skeleton
  profiles, the body-part graph;
* :mod:`jaxcontact.io`: BVH files, atomic writes, model and skeleton storage;
* :mod:`jaxcontact.representation`: the 12·J features and hip signal, contact labels, reconstruction;
* :mod:`jaxcontact.datasets`: adapters, take-level split, windows, statistics, cache;
* :mod:`jaxcontact.nn`: the Flax modules;
* :mod:`jaxcontact.fdelta` and :mod:`jaxcontact.manifold`: the trained models as pytrees and the pure
  functions that use them, with their training and evaluation;
* :mod:`jaxcontact.training`: the shared training loop; :mod:`jaxcontact.metrics`: the paper's metrics;
* :mod:`jaxcontact.control`: editing through the hip; :mod:`jaxcontact.render`: figures;
* :mod:`jaxcontact.pipeline`: the file-to-file jobs over motions (:func:`transfer_motion`,
  :func:`project_motion`, :func:`sample_motion`, :func:`edit_motion`), run by a model's
  :class:`InferenceRules`;
  :mod:`jaxcontact.demo`: the demo on the bundled clips; :mod:`jaxcontact.cli`: the ``jaxcontact`` command.

The model stages (and Flax, Optax, Orbax) are imported on first use, so reading BVH files and labelling
contacts stays light.
"""

from __future__ import annotations

import importlib

from .core import rotations
from .core.motion import Motion, default_channels
from .core.skeleton import Skeleton, forward_kinematics, forward_kinematics_loop, global_to_local
from .core.rules import InferenceRules
from .io.bvh import BvhError, load_bvh, parse_bvh, save_bvh
from .pipeline import DialWeights, edit_motion, project_motion, sample_motion, transfer_motion
from .representation.clip import Clip, decode_clip, encode_motion

__version__ = "0.1.0"

_SUBPACKAGES = ("classifier", "control", "core", "datasets", "demo", "fdelta", "io", "manifold", "metrics", "nn",
                "pipeline", "render", "representation", "training", "transfer")

__all__ = [
    "BvhError", "Clip", "DialWeights", "InferenceRules", "Motion", "Skeleton", "decode_clip", "default_channels",
    "edit_motion", "encode_motion", "project_motion", "sample_motion", "transfer_motion",
    "forward_kinematics", "forward_kinematics_loop", "global_to_local", "load_bvh", "load_fdelta",
    "load_manifold", "load_transfer", "load_style_classifier", "parse_bvh", "rotations", "save_bvh", *_SUBPACKAGES,
]


def load_fdelta(checkpoint=None):
    """The f_δ model (a :class:`jaxcontact.fdelta.ContactModel` pytree) of a training workdir or
    ``.msgpack`` file; the bundled default (trained on Bandai-Namco, CC BY-NC 4.0) when ``checkpoint`` is
    None."""
    from .fdelta import load

    return load(checkpoint)


def load_manifold(checkpoint=None):
    """The motion manifold (a :class:`jaxcontact.manifold.ManifoldModel` pytree) of a training workdir or
    ``.msgpack`` file; the bundled default (trained on Bandai-Namco, CC BY-NC 4.0) when ``checkpoint`` is
    None."""
    from .manifold import load

    return load(checkpoint)


def load_transfer(checkpoint=None):
    """The style-transfer model (a :class:`jaxcontact.transfer.TransferModel` pytree, with the frozen
    manifold and f_δ it decodes through) of a training workdir or ``.msgpack`` file; the bundled default
    (trained on Bandai-Namco, CC BY-NC 4.0) when ``checkpoint`` is None."""
    from .transfer import load

    return load(checkpoint)


def load_style_classifier(checkpoint=None):
    """The style classifier (a :class:`jaxcontact.classifier.StyleClassifier` pytree) behind SA and style
    FMD; the bundled default (trained on Bandai-Namco dataset 2, CC BY-NC 4.0) when ``checkpoint`` is None."""
    from .classifier import load

    return load(checkpoint)


def __getattr__(name):
    if name in _SUBPACKAGES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
