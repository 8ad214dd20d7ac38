"""Training the manifold on a windowed dataset, through the shared loop."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..core.profiles import get_profile
from ..datasets import WindowDataset
from ..io.storage import skeleton_to_json
from ..nn.manifold import Manifold
from ..training import fit, workdir_config
from .configs import ManifoldTrainConfig
from .losses import manifold_loss
from .model import ManifoldModel

__all__ = ["train_manifold"]


# fields of ManifoldConfig that only the loss reads: a run may continue a model with other values of them
LOSS_FIELDS = ("beta", "kl_reduction", "smooth_l1_delta", "velocity_integral_weight", "foot_contact_weight",
               "prior_fraction", "dropout")


def train_manifold(ds: WindowDataset, workdir, cfg: ManifoldTrainConfig, resume=False, callback=None,
                   stop_after=None, data_args=None, init_from: ManifoldModel | None = None) -> ManifoldModel:
    """Train the manifold on the training windows of ``ds`` (β-VAE); with ``cfg.validation_fraction``
    the validation takes are left out (evaluate them with ``ds.with_validation(...)`` and split ``val``).

    ``init_from``: a trained manifold to start from instead of a random initialisation (a fresh optimiser
    state; ``resume`` continues a run instead). Its network must be the one ``cfg.model`` builds (the
    loss-only fields of :data:`LOSS_FIELDS` may differ) and its normalisation statistics those of ``ds``'s
    training split, else a ``ValueError`` says which; where it came from is recorded in ``config.json``
    under ``init_from``."""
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

    init_record = {}
    if init_from is not None:
        init, init_record = _initial_from(init_from, cfg, ds)
    elif resume and (Path(workdir) / "config.json").is_file():  # a continued run keeps its origin
        saved = workdir_config(workdir, "manifold")
        init_record = {"init_from": saved["init_from"]} if "init_from" in saved else {}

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
                  "data": data_args or {}, **init_record}
    params, last = fit(workdir=workdir, init_params=init, loss_fn=manifold_loss(net, cfg.model, (mean, std, hip_std), feet, ds.config.eps_v),
                       get_batch=get_batch,
                       num_examples=len(starts), config=cfg.train, run_config=run_config, resume=resume,
                       callback=callback, stop_after=stop_after)
    return ManifoldModel(cfg.model, params, np.asarray(mean), np.asarray(std), np.asarray(hip_std), ds.skeleton,
                         ds.profile, {"last_metrics": last}, cfg.data.window)


def check_network(model: ManifoldModel, cfg: ManifoldTrainConfig):
    """A ``ValueError`` naming what differs unless ``model`` is the network (and window) ``cfg`` trains; the
    loss-only fields of :data:`LOSS_FIELDS` may differ."""
    diff = {f.name: (getattr(model.config, f.name), getattr(cfg.model, f.name)) for f in dataclasses.fields(cfg.model)
            if f.name not in LOSS_FIELDS and getattr(model.config, f.name) != getattr(cfg.model, f.name)}
    if diff:
        raise ValueError(f"the manifold to start from is another network than this run's: (its value, this run's) {diff}")
    if model.window != cfg.data.window:
        raise ValueError(f"the manifold to start from has {model.window}-frame windows, this run {cfg.data.window}")


def _initial_from(model: ManifoldModel, cfg: ManifoldTrainConfig, ds: WindowDataset):
    """``(init_params, record)`` starting a run from ``model``'s parameters, after checking that it is the
    network and the data this run would build."""
    check_network(model, cfg)
    if tuple(model.skeleton.names) != tuple(ds.skeleton.names):
        raise ValueError(f"the manifold to start from is on the skeleton {list(model.skeleton.names)}, "
                         f"this run's data on {list(ds.skeleton.names)}")
    for name, a, b in (("feature mean", model.feature_mean, ds.stats.feature_mean),
                       ("feature std", model.feature_std, ds.stats.feature_std), ("hip std", model.hip_std, ds.stats.hip_std)):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            raise ValueError(f"the manifold to start from has a {name} of shape {a.shape}, this run's data {b.shape}")
        if not np.allclose(a, b, rtol=1e-4, atol=1e-5):
            raise ValueError(f"the manifold to start from was trained with another {name} (largest difference "
                             f"{float(np.max(np.abs(a - b))):.3g}); it was trained on other data or another split")
    params = jax.tree_util.tree_map(lambda a: jnp.asarray(a, jnp.float32), model.params)
    info = model.info or {}
    record = {"init_from": {"path": info.get("path", info.get("workdir")), "step": info.get("step"),
                            "model_config": dataclasses.asdict(model.config)}}
    return (lambda rng: params), record
