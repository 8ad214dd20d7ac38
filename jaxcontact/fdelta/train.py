"""Training f_δ (the hip → contact network) on a windowed dataset, through the shared loop."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from ..datasets import WindowDataset
from ..nn.contact_net import ContactNet, surrogate_bce
from ..training import fit
from .configs import CONFIGS, ContactTrainConfig
from .model import ContactModel

__all__ = ["train_contact", "contact_loss"]


def contact_loss(net: ContactNet, cfg: ContactTrainConfig):
    """``loss_fn(params, batch, rng)``: the surrogate BCE on windows of normalised hip, each window scaled
    by a factor in ``cfg.scale_range`` with probability ``cfg.scale_prob``."""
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


def train_contact(ds: WindowDataset, workdir, cfg: ContactTrainConfig = CONFIGS["paper"], resume=False,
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
    params, last = fit(workdir=workdir, init_params=init, loss_fn=contact_loss(net, cfg), get_batch=get_batch,
                    num_examples=len(train_ids), config=cfg.train, run_config=run_config, resume=resume,
                    callback=callback, stop_after=stop_after)
    return ContactModel(cfg.model, params, hip_std, {"profile": ds.profile, "last_metrics": last})
