"""The style classifier behind the paper's style metrics (style accuracy SA and style FMD)."""

from .model import (DEFAULT_CLASSIFIER, StyleClassifier, clip_embedding, clip_logits, embedding, load, logits,
                    probabilities)
from .configs import CONFIGS, ClassifierTrainConfig

__all__ = ["DEFAULT_CLASSIFIER", "StyleClassifier", "clip_embedding", "clip_logits", "embedding", "load", "logits",
           "probabilities", "CONFIGS", "ClassifierTrainConfig", "evaluate_classifier", "labelled_clips",
           "train_classifier"]

# the training side is imported when first asked for: loading and running a model never imports the trainer
# (optax, orbax)
_LAZY = {"evaluate_classifier": ".train", "labelled_clips": ".train", "train_classifier": ".train"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
