"""Training and evaluating the style classifier on the style labels of a windowed dataset."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ..datasets import WindowDataset
from ..nn.classifier import StyleNet
from ..training import fit
from ..transfer.model import encoder_stats
from .configs import CONFIGS, ClassifierTrainConfig
from .model import StyleClassifier, clip_logits, init_params

__all__ = ["ClassifierTrainConfig", "CONFIGS", "labelled_clips", "train_classifier", "evaluate_classifier"]




def labelled_clips(ds: WindowDataset, split: str, styles_from: str | None, labels=None):
    """``(clip ids, label index per clip, labels)`` of the clips of ``split`` with a style label."""
    clips = [int(c) for c in ds.clip_ids(split) if styles_from is None or ds.sources[c].take.startswith(styles_from)]
    labels = tuple(sorted({ds.sources[c].style for c in clips})) if labels is None else tuple(labels)
    clips = [c for c in clips if ds.sources[c].style in labels]
    return np.asarray(clips, np.int64), np.asarray([labels.index(ds.sources[c].style) for c in clips]), labels


def train_classifier(ds: WindowDataset, workdir, cfg: ClassifierTrainConfig = CONFIGS["default"], resume=False,
                     callback=None, stop_after=None, run_args=None) -> StyleClassifier:
    """Cross-entropy on windows at every start of the training clips (validation takes left out)."""
    ds = ds.with_validation(cfg.validation_fraction, cfg.validation_seed)
    clips, y, labels = labelled_clips(ds, "train", cfg.styles_from)
    model_cfg = dataclasses.replace(cfg.model, classes=len(labels))
    label_of_clip = np.full(ds.num_clips, -1)
    label_of_clip[clips] = y
    starts = ds.window_starts("train")
    starts = starts[label_of_clip[starts[:, 0]] >= 0]
    T = ds.config.window
    J = len(ds.skeleton.names)
    sample = np.random.default_rng(0).choice(len(starts), size=min(2048, len(starts)), replace=False)
    mean, std = encoder_stats(ds.gather(starts[sample])["features"])
    net = StyleNet(model_cfg)
    frozen = StyleClassifier(model_cfg, None, mean, std, labels, T)

    def loss_fn(params, batch, rng, fz):
        from .model import classifier_input

        x = classifier_input(fz, batch["features"])
        lg = net.apply({"params": params}, x, deterministic=False, rngs={"dropout": rng})
        loss = jnp.mean(optax.softmax_cross_entropy_with_integer_labels(lg, batch["label"]))
        return loss, {"accuracy": jnp.mean(jnp.argmax(lg, -1) == batch["label"])}

    def get_batch(idx):
        w = starts[idx]
        return {"features": ds.gather(w)["features"].astype(np.float32), "label": label_of_clip[w[:, 0]].astype(np.int32)}

    run_config = {"model": "style_classifier", "model_config": dataclasses.asdict(model_cfg), "labels": list(labels),
                  "window": T, "feature_mean": mean.tolist(), "feature_std": std.tolist(),
                  "styles_from": cfg.styles_from, "train_windows": int(len(starts)),
                  "validation": {"fraction": cfg.validation_fraction, "seed": cfg.validation_seed,
                                 "clips": int(len(ds.clip_ids("val")))}, **(run_args or {})}
    params, last = fit(workdir=workdir, init_params=lambda rng: init_params(model_cfg, J, T, rng), loss_fn=loss_fn,
                       get_batch=get_batch, num_examples=len(starts), config=cfg.train, run_config=run_config,
                       resume=resume, callback=callback, stop_after=stop_after, frozen=frozen)
    return dataclasses.replace(frozen, params=jax.device_get(params), info={"last_metrics": last})


def evaluate_classifier(model: StyleClassifier, ds: WindowDataset, split: str = "test",
                        styles_from: str | None = "dataset-2", validation_fraction: float = 0.1,
                        validation_seed: int = 1) -> dict:
    """Accuracy on the windows (stride grid) and on whole clips (mean logits) of ``split``, with the
    clip confusion matrix (rows: true label, columns: predicted, in ``labels`` order)."""
    from .model import window_outputs

    if split == "val":
        ds = ds.with_validation(validation_fraction, validation_seed)
    clips, y, labels = labelled_clips(ds, split, styles_from, model.labels)
    n = len(labels)
    conf = np.zeros((n, n), np.int64)
    win_right = win_total = 0
    for c, lab in zip(clips, y):
        f = ds.features[ds.clip_slice(c)]
        lg = clip_logits(model, f)
        conf[lab, int(np.argmax(lg))] += 1
        T = model.window
        if len(f) >= T:
            ws = np.stack([f[s : s + T] for s in range(0, len(f) - T + 1, T // 2)])
            wl, _ = window_outputs(model, ws)
            win_right += int(np.sum(np.argmax(np.asarray(wl), -1) == lab))
            win_total += len(ws)
    per_label = {labels[k]: float(conf[k, k] / max(conf[k].sum(), 1)) for k in range(n)}
    return {"split": split, "clips": int(len(clips)), "clip_accuracy": float(np.trace(conf) / max(conf.sum(), 1)),
            "windows": int(win_total), "window_accuracy": float(win_right / max(win_total, 1)),
            "per_label_clip_accuracy": per_label, "labels": list(labels), "confusion": conf.tolist()}
