"""Training the manifold on a windowed dataset, through the shared loop."""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np

from ..core.profiles import get_profile
from ..datasets import WindowDataset
from ..io.storage import skeleton_to_json
from ..nn.manifold import Manifold
from ..training import fit
from .configs import ManifoldTrainConfig
from .losses import manifold_loss
from .model import ManifoldModel

__all__ = ["train_manifold"]


def train_manifold(ds: WindowDataset, workdir, cfg: ManifoldTrainConfig, resume=False, callback=None,
                   stop_after=None, data_args=None) -> ManifoldModel:
    """Train the manifold on the training windows of ``ds`` (β-VAE); with ``cfg.validation_fraction``
    the validation takes are left out (evaluate them with ``ds.with_validation(...)`` and split ``val``)."""
    ds = ds.with_validation(cfg.validation_fraction, cfg.validation_seed)
    starts = ds.window_starts("train") if cfg.random_offsets else ds.windows[ds.window_ids("train")]
    if len(starts) == 0:
        raise ValueError("the dataset has no training windows")
    J = len(ds.skeleton.names)
    mean, std = ds.stats.feature_mean, ds.stats.feature_std
    hip_std = ds.stats.hip_std
    feet = get_profile(ds.profile).foot_indices(ds.skeleton)
    net = Manifold(cfg.model, 12 * J)
    T = cfg.data.window

    def init(rng):
        return net.init({"params": rng}, jnp.zeros((1, T, 12 * J)), jnp.zeros((1, T, 3)))["params"]

    def get_batch(idx):
        b = ds.gather(starts[idx])
        x = ((b["features"] - mean) / std).reshape(len(idx), T, 12 * J).astype(np.float32)
        return {"x": x, "h": (b["hip"] / hip_std).astype(np.float32)}

    run_config = {"model": "manifold", "model_config": dataclasses.asdict(cfg.model),
                  "data_config": dataclasses.asdict(cfg.data), "feature_mean": mean.tolist(),
                  "feature_std": std.tolist(), "hip_std": hip_std.tolist(), "profile": ds.profile,
                  "skeleton": skeleton_to_json(ds.skeleton), "train_windows": int(len(starts)),
                  "random_offsets": cfg.random_offsets,
                  "validation": {"fraction": cfg.validation_fraction, "seed": cfg.validation_seed,
                                 "clips": int(len(ds.clip_ids("val")))},
                  "data": data_args or {}}
    params, last = fit(workdir=workdir, init_params=init, loss_fn=manifold_loss(net, cfg.model, (mean, std, hip_std), feet, ds.config.eps_v),
                       get_batch=get_batch,
                       num_examples=len(starts), config=cfg.train, run_config=run_config, resume=resume,
                       callback=callback, stop_after=stop_after)
    return ManifoldModel(cfg.model, params, np.asarray(mean), np.asarray(std), np.asarray(hip_std), ds.skeleton,
                         ds.profile, {"last_metrics": last}, cfg.data.window)
