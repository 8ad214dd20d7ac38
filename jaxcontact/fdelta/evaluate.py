"""Evaluating f_δ: Contact Precision-Recall of its states against the labels, on whole clips."""

from __future__ import annotations

import jax
import numpy as np

from ..core.rules import InferenceRules
from ..datasets import WindowDataset
from ..metrics import contact_precision_recall
from .model import ContactModel, logits

__all__ = ["evaluate_contact", "clip_arrays", "predict_states"]

_logits = jax.jit(logits)  # compiled once per clip length


def clip_arrays(ds: WindowDataset, split: str = "all"):
    """Per-clip ``(hip (F, 3), contacts (F, 2))`` of the clips in ``split``."""
    return [(np.asarray(ds.hip[ds.clip_slice(c)]), np.asarray(ds.contacts[ds.clip_slice(c)])) for c in ds.clip_ids(split)]


def evaluate_contact(model: ContactModel, clips, seed: int = 0, scale_range=(0.5, 1.5)) -> dict:
    """Contact Precision-Recall of f_δ(h) > 0.5 against the labels, on whole clips; and the same with
    every clip's hip signal multiplied by a random factor in ``scale_range`` (seeded)."""
    rng = np.random.default_rng(seed)
    factors = rng.uniform(*scale_range, size=len(clips))
    preds, scaled, refs = [], [], []
    for (hip, ref), s in zip(clips, factors):
        preds.append(np.asarray(_logits(model, hip)) > 0)
        scaled.append(np.asarray(_logits(model, hip * s)) > 0)
        refs.append(ref)
    plain = contact_precision_recall(preds, refs)
    sc = contact_precision_recall(scaled, refs)
    frames = sum(len(r) for r in refs)
    return {
        "precision": plain.precision, "recall": plain.recall,
        "scaled_precision": sc.precision, "scaled_recall": sc.recall,
        "clips": len(clips), "events": plain.reference, "frames": frames,
        "matched": plain.matched, "predicted_events": plain.predicted,
        "scaled_matched": sc.matched, "scaled_predicted_events": sc.predicted,
        "frame_accuracy": float(np.mean(np.concatenate([(p == (r > 0)).ravel() for p, r in zip(preds, refs)]))),
        # f_δ is judged on the data's own hip signals and labels: no reconstruction is involved
        **dict.fromkeys(InferenceRules().reconstruction()),
    }


def predict_states(model: ContactModel, hip) -> np.ndarray:
    """Contact states ``(F, 2)`` of one clip's raw hip signal ``(F, 3)`` as a numpy bool array (jitted
    once per clip length)."""
    return np.asarray(_logits(model, hip)) > 0
