"""f_δ, the network that predicts foot contacts from the hip velocity (supplement §1.2.1).

Pure functions of a :class:`ContactModel` pytree and the raw hip signal ``h (..., T, 3)``:
:func:`predict` (contact states), :func:`probability` (smooth, for gradients), :func:`hard_probability`
(the paper's HardSigmoid output) and :func:`logits`; :func:`load` reads a training workdir, a bundled
``.msgpack`` or (no argument) the bundled default; :func:`train_contact` and :func:`evaluate_contact`
train and score it.
"""

from .configs import CONFIGS, ContactTrainConfig
from .evaluate import clip_arrays, evaluate_contact
from .model import DEFAULT_MODEL, ContactModel, hard_probability, load, logits, predict, probability

__all__ = ["CONFIGS", "ContactModel", "ContactTrainConfig", "DEFAULT_MODEL", "clip_arrays", "contact_loss",
           "evaluate_contact", "hard_probability", "load", "logits", "predict", "probability", "train_contact"]

# the training side is imported when first asked for: loading and running a model never imports the trainer
# (optax, orbax)
_LAZY = {"contact_loss": ".train", "train_contact": ".train"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
