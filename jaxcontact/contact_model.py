"""Training and evaluating f_δ (the hip → contact network) on a windowed dataset."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from . import datasets as D
from .metrics import contact_precision_recall
from .models.contact_net import ContactModel, ContactNet, ContactNetConfig, surrogate_bce
from .train import TrainConfig, fit, restore_params

__all__ = ["DEFAULT_MODEL", "ContactTrainConfig", "train_contact", "evaluate_contact", "load_contact_model",
           "clip_arrays"]

DEFAULT_MODEL = Path(__file__).resolve().parent / "data" / "models" / "fdelta_bandai.msgpack"


@dataclasses.dataclass(frozen=True)
class ContactTrainConfig:
    """f_δ training: the supplement's AdamW (lr 1e-4, weight decay 1e-2); random hip scaling in
    ``scale_range`` on a ``scale_prob`` share of the windows (the evaluation's scaled test uses the
    same range)."""

    train: TrainConfig = TrainConfig(steps=20000, batch_size=256, learning_rate=1e-4, weight_decay=1e-2,
                                     checkpoint_every=1000, log_every=100)
    model: ContactNetConfig = ContactNetConfig()
    data: D.DatasetConfig = D.DatasetConfig()
    scale_range: tuple[float, float] = (0.5, 1.5)
    scale_prob: float = 0.5


def _loss_fn(net: ContactNet, cfg: ContactTrainConfig):
    lo, hi = cfg.scale_range

    def loss_fn(params, batch, rng):
        h, y = batch["hip"], batch["contacts"]
        k1, k2 = jax.random.split(rng)
        s = jax.random.uniform(k1, (h.shape[0], 1, 1), minval=lo, maxval=hi)
        use = jax.random.bernoulli(k2, cfg.scale_prob, (h.shape[0], 1, 1))
        h = h * jnp.where(use, s, 1.0)
        logits = net.apply({"params": params}, h)
        loss = jnp.mean(surrogate_bce(logits, y))
        acc = jnp.mean((logits > 0) == (y > 0.5))
        return loss, {"frame_accuracy": acc}

    return loss_fn


def train_contact(ds: D.WindowDataset, workdir, cfg: ContactTrainConfig = ContactTrainConfig(), resume=False,
                  callback=None, stop_after=None, data_args: dict | None = None) -> ContactModel:
    """Train f_δ on the training windows of ``ds``; checkpoints and logs go to ``workdir``."""
    train_ids = ds.window_ids("train")
    if len(train_ids) == 0:
        raise ValueError("the dataset has no training windows")
    hip_std = np.asarray(ds.stats.hip_std, np.float32)
    net = ContactNet(cfg.model)
    T = cfg.data.window

    def init(rng):
        return net.init(rng, jnp.zeros((1, T, 3)))["params"]

    def get_batch(idx):
        b = ds.batch(train_ids[idx])
        return {"hip": b["hip"] / hip_std, "contacts": b["contacts"].astype(np.float32)}

    run_config = {
        "model": "contact_net",
        "model_config": dataclasses.asdict(cfg.model),
        "data_config": dataclasses.asdict(cfg.data),
        "scale_range": list(cfg.scale_range), "scale_prob": cfg.scale_prob,
        "hip_std": hip_std.tolist(), "profile": ds.profile,
        "train_windows": int(len(train_ids)), "train_clips": int((ds.test == 0).sum()),
        "data": data_args or {},
    }
    params, last = fit(workdir=workdir, init_params=init, loss_fn=_loss_fn(net, cfg), get_batch=get_batch,
                    num_examples=len(train_ids), config=cfg.train, run_config=run_config, resume=resume,
                    callback=callback, stop_after=stop_after)
    return ContactModel(cfg.model, params, hip_std, {"profile": ds.profile, "last_metrics": last})


def load_contact_model(path=None) -> ContactModel:
    """A trained f_δ: a training workdir (its latest checkpoint), a bundled ``.msgpack`` file, or the
    package's default (trained on Bandai-Namco) when ``path`` is None."""
    path = Path(path) if path is not None else DEFAULT_MODEL
    if path.is_dir():
        meta = json.loads((path / "config.json").read_text())
        if meta.get("model") != "contact_net":
            raise ValueError(f"{path} holds a {meta.get('model')!r} model, not f_δ")
        mc = meta["model_config"]
        cfg = ContactNetConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in mc.items()})
        template = ContactNet(cfg).init(jax.random.PRNGKey(0), jnp.zeros((1, 16, 3)))["params"]
        params, step = restore_params(path, template)
        return ContactModel(cfg, params, np.asarray(meta["hip_std"], np.float32),
                            {"profile": meta.get("profile"), "step": step, "workdir": str(path)})
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no f_δ model here (a training workdir or a .msgpack file)")
    return ContactModel.load(path)


def clip_arrays(ds: D.WindowDataset, split: str = "all"):
    """Per-clip ``(hip (F, 3), contacts (F, 2))`` of the clips in ``split``."""
    return [(np.asarray(ds.hip[ds.clip_slice(c)]), np.asarray(ds.contacts[ds.clip_slice(c)])) for c in ds.clip_ids(split)]


def evaluate_contact(model: ContactModel, clips, seed: int = 0, scale_range=(0.5, 1.5)) -> dict:
    """Contact Precision-Recall of f_δ(h) > 0.5 against the labels, on whole clips; and the same with
    every clip's hip signal multiplied by a random factor in ``scale_range`` (seeded)."""
    rng = np.random.default_rng(seed)
    factors = rng.uniform(*scale_range, size=len(clips))
    apply = jax.jit(model.logits)
    preds, scaled, refs = [], [], []
    for (hip, ref), s in zip(clips, factors):
        preds.append(np.asarray(apply(hip)) > 0)
        scaled.append(np.asarray(apply(hip * s)) > 0)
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
    }
