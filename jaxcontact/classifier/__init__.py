"""The style classifier behind the paper's style metrics (style accuracy SA and style FMD)."""

from .model import (DEFAULT_CLASSIFIER, StyleClassifier, clip_embedding, clip_logits, embedding, load, logits,
                    probabilities)
from .train import CONFIGS, ClassifierTrainConfig, evaluate_classifier, labelled_clips, train_classifier

__all__ = ["DEFAULT_CLASSIFIER", "StyleClassifier", "clip_embedding", "clip_logits", "embedding", "load", "logits",
           "probabilities", "CONFIGS", "ClassifierTrainConfig", "evaluate_classifier", "labelled_clips",
           "train_classifier"]
