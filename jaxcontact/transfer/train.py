"""Training the generator on pairs of windows through the shared loop, with the manifold and f_δ frozen."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..datasets import WindowDataset
from ..fdelta.model import ContactModel
from ..manifold.model import ManifoldModel
from ..training import fit, workdir_config
from .configs import TransferTrainConfig
from .losses import transfer_loss
from .model import TransferModel, encoder_stats, init_params, skeleton_graph

__all__ = ["train_transfer", "TrainingPairs"]


@dataclasses.dataclass
class TrainingPairs:
    """Content windows (at every start of the training clips whose take starts with ``contents_from``; None:
    every training clip) and, for each, a style window of another style label (from the clips whose take
    starts with ``styles_from``), drawn from the index alone (seeded), so a resumed run sees the same pairs.
    A content clip outside the style clips whose label is one of theirs is paired with the other labels only."""

    ds: WindowDataset
    starts: np.ndarray  # (N, 2) content windows
    style_of_clip: np.ndarray  # (C,) style label index per clip that gives style windows (-1: none)
    by_style: list  # per label, the starts of its training windows
    label_of_clip: np.ndarray  # (C,) style label index per clip (-1: a label the style clips do not have)
    style_starts: np.ndarray  # (M, 2) the style clips' windows (the encoder statistics' sample)
    seed: int
    labels: tuple[str, ...] = ()
    label_weights: np.ndarray | None = None  # (labels,) L_style's weight by the style window's label

    @classmethod
    def build(cls, ds: WindowDataset, split: str, styles_from: str | None, seed: int,
              style_labels=(), contents_from: str | None = "styles") -> "TrainingPairs":
        """``contents_from``: ``"styles"`` (the default) takes the content windows from the style clips."""
        taken = lambda c, prefix: prefix is None or ds.sources[c].take.startswith(prefix)  # noqa: E731
        clips = [c for c in ds.clip_ids(split) if taken(c, styles_from)]
        labels = sorted({ds.sources[c].style for c in clips})
        if len(labels) < 2:
            raise ValueError(f"training pairs need clips of at least two style labels, got {labels}")
        style_of_clip, label_of_clip = np.full(ds.num_clips, -1), np.full(ds.num_clips, -1)
        for c in clips:
            style_of_clip[c] = labels.index(ds.sources[c].style)
        for c in range(ds.num_clips):
            label_of_clip[c] = labels.index(ds.sources[c].style) if ds.sources[c].style in labels else -1
        all_starts = ds.window_starts(split)
        style_starts = all_starts[style_of_clip[all_starts[:, 0]] >= 0]
        if contents_from == "styles":
            starts = style_starts
        else:
            content = np.array([taken(c, contents_from) for c in range(ds.num_clips)], bool)
            starts = all_starts[content[all_starts[:, 0]]]  # the split's windows, of the clips taken
            if not len(starts):
                raise ValueError(f"no {split} clip's take starts with {contents_from!r}")
        by_style = [style_starts[style_of_clip[style_starts[:, 0]] == k] for k in range(len(labels))]
        weights = None
        if style_labels:
            unknown = sorted({k for k, _ in style_labels} - set(labels))
            if unknown:
                raise ValueError(f"L_style is weighted for the style labels {unknown}, which the training pairs do "
                                 f"not have (they have {labels})")
            weights = np.ones(len(labels), np.float32)
            for k, w in style_labels:
                weights[labels.index(k)] = w
        return cls(ds, starts, style_of_clip, by_style, label_of_clip, style_starts, seed, tuple(labels), weights)

    def style_partner(self, i: int) -> np.ndarray:
        rng = np.random.default_rng([self.seed, int(i)])
        own = self.label_of_clip[self.starts[i, 0]]
        others = [k for k in range(len(self.by_style)) if k != own and len(self.by_style[k])]
        k = others[rng.integers(len(others))]
        return self.by_style[k][rng.integers(len(self.by_style[k]))]

    def batch(self, idx, manifold: ManifoldModel) -> dict:
        c = self.ds.gather(self.starts[idx])
        partners = np.stack([self.style_partner(i) for i in idx])
        s = self.ds.gather(partners)
        mean, std, hs = (np.asarray(a) for a in (manifold.feature_mean, manifold.feature_std, manifold.hip_std))
        out = {"x_c": ((c["features"] - mean) / std).astype(np.float32), "h_c": (c["hip"] / hs).astype(np.float32),
               "x_s": ((s["features"] - mean) / std).astype(np.float32), "h_s": (s["hip"] / hs).astype(np.float32)}
        if self.label_weights is not None:
            out["w_style"] = self.label_weights[self.style_of_clip[partners[:, 0]]]
        return out


def train_transfer(ds: WindowDataset, manifold: ManifoldModel, fdelta: ContactModel, workdir, cfg: TransferTrainConfig,
                   resume=False, callback=None, stop_after=None, run_args=None, init_from=None) -> TransferModel:
    """Train the generator (the manifold and f_δ stay frozen) on pairs from the training takes of ``ds``
    (with ``cfg.validation_fraction``, the validation takes are left out); ``ds`` must have the manifold's
    skeleton and window length.

    ``init_from``: a trained :class:`TransferModel` to start from instead of a random initialisation (a
    continued run with its own learning-rate schedule and a fresh optimiser state). It must have this run's
    generator configuration, frozen models' skeleton and encoder statistics; its step and origin are
    recorded in ``config.json`` under ``init_from``, with where it came from: its ``info["path"]`` where the
    caller put one (the command line puts the ``--init-from`` argument there), else its training workdir."""
    if tuple(ds.skeleton.names) != tuple(manifold.skeleton.names):
        raise ValueError(f"the dataset's skeleton {list(ds.skeleton.names)} is not the manifold's "
                         f"{list(manifold.skeleton.names)}")
    if ds.config.window != manifold.window:
        raise ValueError(f"the dataset's windows have {ds.config.window} frames, the manifold's {manifold.window}")
    saved = resumed_config(workdir, cfg.weights) if resume else None  # refused before anything is built
    ds = ds.with_validation(cfg.validation_fraction, cfg.validation_seed)
    pairs = TrainingPairs.build(ds, "train", cfg.styles_from, cfg.train.seed, cfg.weights.style_labels,
                                cfg.contents_from)
    gcfg = dataclasses.replace(cfg.model, latent_tokens=manifold.latent_shape(manifold.window)[0],
                               latent_width=manifold.latent_shape(manifold.window)[1])
    # the graph encoders' statistics from the style clips' windows, whatever the contents (so a run with more
    # contents can continue one without them)
    sample = np.random.default_rng(0).choice(len(pairs.style_starts), size=min(2048, len(pairs.style_starts)),
                                             replace=False)
    emean, estd = encoder_stats(ds.gather(pairs.style_starts[sample])["features"])
    graph = skeleton_graph(manifold.skeleton, manifold.profile)
    frozen = TransferModel(gcfg, None, emean, estd, manifold, fdelta, graph)
    J, T = manifold.num_joints, manifold.window
    init = lambda rng: init_params(gcfg, graph, J, T, rng)
    init_record = {}
    if init_from is not None:
        init, init_record = _initial_from(init_from, frozen)
    elif saved is not None:  # a continued run keeps its origin on resume
        init_record = {"init_from": saved["init_from"]} if "init_from" in saved else {}
    run_config = {"model": "transfer", "model_config": dataclasses.asdict(gcfg),
                  "weights": dataclasses.asdict(cfg.weights), "stack_motions": cfg.stack_motions, "encoder_mean": emean.tolist(),
                  "encoder_std": estd.tolist(), "styles": list(pairs.labels), "styles_from": cfg.styles_from,
                  "contents_from": cfg.contents_from,
                  "train_windows": int(len(pairs.starts)),
                  "validation": {"fraction": cfg.validation_fraction, "seed": cfg.validation_seed,
                                 "clips": int(len(ds.clip_ids("val")))},
                  **init_record, **(run_args or {})}
    params, last = fit(workdir=workdir, init_params=init,
                       loss_fn=transfer_loss(cfg.weights, stack=cfg.stack_motions),
                       get_batch=lambda idx: pairs.batch(idx, manifold),
                       num_examples=len(pairs.starts), config=cfg.train, run_config=run_config, resume=resume,
                       callback=callback, stop_after=stop_after, frozen=frozen)
    return dataclasses.replace(frozen, params=jax.device_get(params), info={"last_metrics": last})


def resumed_config(workdir, weights) -> dict | None:
    """The ``config.json`` of a run to resume in ``workdir`` (None when there is none yet), after checking
    that it was trained with the loss ``weights``: a resumed run keeps its loss."""
    if not (Path(workdir) / "config.json").is_file():
        return None
    saved = workdir_config(workdir, "transfer")
    # a weight added to LossWeights after the run was made is at its default there
    recorded = saved.get("weights")
    if recorded is not None and not set(recorded) - {f.name for f in dataclasses.fields(weights)}:
        recorded = dataclasses.asdict(type(weights)(**recorded))
    if recorded is not None and recorded != dataclasses.asdict(weights):
        raise ValueError(f"{workdir} was trained with the loss weights {saved['weights']}, not "
                         f"{dataclasses.asdict(weights)}; a resumed run keeps its loss")
    return saved


def _initial_from(model: TransferModel, frozen: TransferModel):
    """``(init_params, record)`` starting a run from ``model``'s parameters, after checking that it is
    the generator this run would build."""
    to_residual = not model.config.hip_residual and frozen.config.hip_residual
    same_otherwise = dataclasses.replace(model.config, hip_residual=frozen.config.hip_residual) == frozen.config
    if not same_otherwise or (model.config.hip_residual and not frozen.config.hip_residual):
        raise ValueError(f"the model to start from has the generator configuration {model.config}, this run "
                         f"{frozen.config} (only the paper's hip head can be continued as a residual one)")
    if tuple(model.manifold.skeleton.names) != tuple(frozen.manifold.skeleton.names):
        raise ValueError(f"the model to start from is on the skeleton {list(model.manifold.skeleton.names)}, "
                         f"this run on {list(frozen.manifold.skeleton.names)}")
    for name, a, b in (("mean", model.encoder_mean, frozen.encoder_mean), ("std", model.encoder_std, frozen.encoder_std)):
        if np.asarray(a).shape != np.asarray(b).shape or not np.allclose(a, b, rtol=1e-5, atol=1e-6):
            raise ValueError(f"the model to start from was trained with other encoder statistics ({name}); "
                             "it was trained on other data or another split")
    params = jax.tree_util.tree_map(lambda a: jnp.asarray(a, jnp.float32), model.params)
    if to_residual:  # a zero correction: the continued run starts with H = the trajectory motion's hip
        params = {**params, "hip_head": jax.tree_util.tree_map(jnp.zeros_like, params["hip_head"])}
    info = model.info or {}
    record = {"init_from": {"path": info.get("path", info.get("workdir")), "step": info.get("step"), "hip_head_zeroed": bool(to_residual),
                            "encoder_stats_max_diff": float(np.max(np.abs(np.asarray(model.encoder_mean) - frozen.encoder_mean)))}}
    return (lambda rng: params), record
