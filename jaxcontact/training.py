"""Training machinery shared by every model: a pure, jitted, data-parallel training step, a
deterministic data order, orbax checkpoints with the configuration beside them, resumption, JSONL
metrics and a guard against non-finite losses.

A model plugs in a loss ``loss_fn(params, batch, rng) -> (loss, aux)``; :func:`fit` drives it. Library
code reports progress only through the ``callback(step, metrics)`` argument.

Parallelism: the batch is split over a one-axis ``data`` mesh of every visible device and the
parameters are replicated; the same code runs on one CPU, several devices, a GPU, or several hosts
(call :func:`maybe_initialize_distributed` first; each host then feeds its slice of the global batch).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, Callable

import flax
import jax
import jax.numpy as jnp
import numpy as np
import optax
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from .core.checks import check_count
from .io.storage import write_json_atomic

__all__ = [
    "TrainConfig",
    "TrainState",
    "NonFiniteLossError",
    "make_optimizer",
    "learning_rate_schedule",
    "make_train_step",
    "data_mesh",
    "batch_indices",
    "fit",
    "maybe_initialize_distributed",
    "restore_params",
    "workdir_config",
]


class NonFiniteLossError(FloatingPointError):
    """Raised when a step produced a non-finite loss; the last good checkpoint is kept."""


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Optimisation and bookkeeping settings (saved with every checkpoint).

    The learning rate rises linearly from 0 over ``warmup_steps``, then is ``constant`` or follows a
    half ``cosine`` from ``learning_rate`` down to ``final_lr_fraction · learning_rate`` at step
    ``decay_steps`` (default: ``steps``; held there after it).
    """

    steps: int = 10000
    batch_size: int = 256
    learning_rate: float = 1e-4
    weight_decay: float = 1e-2
    warmup_steps: int = 0
    clip_norm: float | None = None
    seed: int = 0
    checkpoint_every: int = 1000
    keep_checkpoints: int = 3
    log_every: int = 50
    lr_schedule: str = "constant"
    final_lr_fraction: float = 0.0
    decay_steps: int | None = None

    def __post_init__(self):
        for name in ("steps", "batch_size", "checkpoint_every", "keep_checkpoints", "log_every"):
            check_count(f"TrainConfig.{name}", getattr(self, name))
        check_count("TrainConfig.warmup_steps", self.warmup_steps, 0)
        check_count("TrainConfig.decay_steps", self.decay_steps, none_ok=True)
        if not (np.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ValueError(f"TrainConfig.learning_rate must be a positive number, got {self.learning_rate!r}")
        if not (np.isfinite(self.weight_decay) and self.weight_decay >= 0):
            raise ValueError(f"TrainConfig.weight_decay must be a number of at least 0, got {self.weight_decay!r}")
        if self.clip_norm is not None and not (np.isfinite(self.clip_norm) and self.clip_norm > 0):
            raise ValueError(f"TrainConfig.clip_norm must be None or a positive number, got {self.clip_norm!r}")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"TrainConfig.lr_schedule must be one of {LR_SCHEDULES}, got {self.lr_schedule!r}")
        if not 0.0 <= self.final_lr_fraction <= 1.0:
            raise ValueError(f"TrainConfig.final_lr_fraction must lie in [0, 1], got {self.final_lr_fraction}")
        if self.lr_schedule == "cosine" and self.schedule_horizon <= self.warmup_steps:
            raise ValueError(
                f"TrainConfig: the cosine decay ends at step {self.schedule_horizon}, which is not after the "
                f"{self.warmup_steps} warm-up steps"
            )

    @property
    def schedule_horizon(self) -> int:
        """The step at which a decaying learning rate reaches its final value."""
        return self.steps if self.decay_steps is None else self.decay_steps


LR_SCHEDULES = ("constant", "cosine")


@flax.struct.dataclass
class TrainState:
    step: jax.Array
    params: Any
    opt_state: Any


def learning_rate_schedule(cfg: TrainConfig):
    """The learning rate as an optax schedule (a function of the step), see :class:`TrainConfig`; a
    plain float when it is constant from the start (no schedule counter in the optimiser state)."""
    peak = cfg.learning_rate
    if cfg.lr_schedule == "cosine":
        return optax.warmup_cosine_decay_schedule(
            0.0, peak, cfg.warmup_steps, cfg.schedule_horizon, end_value=peak * cfg.final_lr_fraction
        )
    if cfg.warmup_steps:
        return optax.join_schedules(
            [optax.linear_schedule(0.0, peak, cfg.warmup_steps), optax.constant_schedule(peak)], [cfg.warmup_steps]
        )
    return peak


def make_optimizer(cfg: TrainConfig) -> optax.GradientTransformation:
    """AdamW on :func:`learning_rate_schedule` with optional global-norm clipping."""
    parts = [optax.clip_by_global_norm(cfg.clip_norm)] if cfg.clip_norm else []
    return optax.chain(*parts, optax.adamw(learning_rate_schedule(cfg), weight_decay=cfg.weight_decay))


def make_train_step(loss_fn: Callable, tx: optax.GradientTransformation):
    """``train_step(state, batch, rng[, frozen]) -> (state, metrics)``: one AdamW step on ``loss_fn``
    (``loss_fn(params, batch, rng[, frozen])``; gradients are taken with respect to ``params`` only, so a
    ``frozen`` pytree, such as pretrained networks the loss runs through, is an argument and never trained).

    The rng of a step is ``fold_in(rng, step)``. A non-finite loss or gradient leaves the state
    unchanged and reports ``finite = False``. Metrics: loss, grad/param/update norms and the aux dict.
    """

    def train_step(state: TrainState, batch, rng, *frozen):
        step_rng = jax.random.fold_in(rng, state.step)
        (loss, aux), grads = jax.value_and_grad(loss_fn, has_aux=True)(state.params, batch, step_rng, *frozen)
        updates, opt_state = tx.update(grads, state.opt_state, state.params)
        params = optax.apply_updates(state.params, updates)
        gnorm = optax.tree.norm(grads)
        finite = jnp.isfinite(loss) & jnp.isfinite(gnorm)
        new = TrainState(state.step + 1, params, opt_state)
        new = jax.tree_util.tree_map(lambda a, b: jnp.where(finite, a, b), new, state)
        metrics = {"loss": loss, "grad_norm": gnorm, "param_norm": optax.tree.norm(state.params),
                   "update_norm": optax.tree.norm(updates), "finite": finite, **aux}
        return new, metrics

    return train_step


def data_mesh() -> Mesh:
    """A one-axis mesh named ``data`` over every visible device."""
    return Mesh(np.asarray(jax.devices()), ("data",))


def maybe_initialize_distributed(enabled: bool) -> None:
    """``jax.distributed.initialize()`` (coordinator from the environment) when asked."""
    if enabled:
        jax.distributed.initialize()


def batch_indices(step: int, n: int, batch_size: int, seed: int) -> np.ndarray:
    """The example indices of a global batch: epoch-wise permutations seeded by (seed, epoch), so a
    resumed run sees exactly the batches an uninterrupted one would."""
    start = step * batch_size
    out = []
    while len(out) < batch_size:
        epoch, offset = divmod(start + len(out), n)
        perm = np.random.default_rng([seed, epoch]).permutation(n)
        out.extend(perm[offset : offset + batch_size - len(out)].tolist())
    return np.asarray(out)


def _to_host(metrics) -> dict:
    out = {}
    for k, v in metrics.items():
        v = np.asarray(v)
        out[k] = bool(v) if v.dtype == bool else float(v)
    return out


def fit(
    *,
    workdir,
    init_params: Callable[[jax.Array], Any],
    loss_fn: Callable,
    get_batch: Callable[[np.ndarray], dict],
    num_examples: int,
    config: TrainConfig,
    run_config: dict,
    resume: bool = False,
    callback: Callable[[int, dict], None] | None = None,
    stop_after: int | None = None,
    frozen: Any = None,
):
    """Train and checkpoint. Returns ``(params, last metrics)``.

    Args:
        workdir: folder for ``checkpoints/``, ``config.json`` and ``metrics.jsonl``.
        init_params: ``rng -> params``.
        loss_fn: ``(params, batch, rng) -> (loss, aux dict)``.
        get_batch: example indices → a batch dict of numpy arrays (this host's slice).
        num_examples: the size of the training set.
        config: optimisation settings; ``run_config``: everything else needed to rebuild the model
            (saved as ``config.json`` beside the checkpoints).
        resume: continue from the latest checkpoint in ``workdir`` (an error if there is none).
        callback: ``callback(step, metrics)`` after every logged step.
        stop_after: stop (after checkpointing) at this step instead of ``config.steps`` (for tests).
        frozen: a pytree passed to ``loss_fn`` as its fourth argument (replicated, not trained, not
            checkpointed), e.g. pretrained models the loss goes through; None: ``loss_fn`` takes three.
    """
    import orbax.checkpoint as ocp

    workdir = Path(workdir).absolute()
    tx = make_optimizer(config)
    mesh = data_mesh()
    n_dev = mesh.devices.size
    if config.batch_size % n_dev:
        raise ValueError(f"batch size {config.batch_size} is not divisible by the {n_dev} devices")
    workdir.mkdir(parents=True, exist_ok=True)
    replicated = NamedSharding(mesh, P())
    sharded = NamedSharding(mesh, P("data"))
    rng = jax.random.PRNGKey(config.seed)
    params = jax.jit(init_params)(jax.random.fold_in(rng, 10**6))  # one program, not one per layer
    state = TrainState(jnp.zeros((), jnp.int32), params, tx.init(params))
    state = jax.device_put(state, replicated)
    full_config = {"train": dataclasses.asdict(config), **run_config}

    options = ocp.CheckpointManagerOptions(
        max_to_keep=config.keep_checkpoints, save_interval_steps=1, create=True, enable_async_checkpointing=False,
        cleanup_tmp_directories=True,
    )
    mngr = ocp.CheckpointManager(workdir / "checkpoints", options=options)
    metrics_path = workdir / "metrics.jsonl"
    latest = mngr.latest_step()
    if latest is not None and not resume:
        raise FileExistsError(f"{workdir} already has checkpoints (latest step {latest}); pass resume to continue")
    if resume:
        if latest is None:
            raise FileNotFoundError(f"no checkpoint to resume from in {workdir / 'checkpoints'}")
        _check_resumable(TrainConfig(**json.loads((workdir / "config.json").read_text())["train"]), config, workdir)
        abstract = jax.tree_util.tree_map(ocp.utils.to_shape_dtype_struct, state)
        state = mngr.restore(latest, args=ocp.args.StandardRestore(abstract))
        state = jax.device_put(state, replicated)
        _truncate_metrics(metrics_path, int(state.step))
    write_json_atomic(workdir / "config.json", full_config)

    extra = () if frozen is None else (jax.device_put(frozen, replicated),)
    step_fn = jax.jit(
        make_train_step(loss_fn, tx),
        in_shardings=(replicated, sharded, replicated) + (replicated,) * len(extra),
        out_shardings=(replicated, replicated),
        donate_argnums=(0,),
    )
    end = config.steps if stop_after is None else min(stop_after, config.steps)
    per_host = config.batch_size // jax.process_count()
    host = jax.process_index()
    metrics = {}
    with open(metrics_path, "a") as log:
        while int(state.step) < end:
            step = int(state.step)
            idx = batch_indices(step, num_examples, config.batch_size, config.seed)
            local = get_batch(idx[host * per_host : (host + 1) * per_host])
            batch = jax.tree_util.tree_map(
                lambda x: jax.make_array_from_process_local_data(sharded, np.asarray(x)), local
            )
            state, m = step_fn(state, batch, rng, *extra)
            if not bool(m["finite"]):
                mngr.wait_until_finished()
                good = mngr.latest_step()
                raise NonFiniteLossError(
                    f"non-finite loss or gradient at step {step} (loss {float(m['loss'])}); training stopped. "
                    f"The last good checkpoint is step {good} in {workdir / 'checkpoints'}."
                )
            done = step + 1
            if done % config.log_every == 0 or done == end:
                metrics = {"step": done, **_to_host(m)}
                log.write(json.dumps(metrics) + "\n")
                log.flush()
                if callback:
                    callback(done, metrics)
            if done % config.checkpoint_every == 0 or done == end:
                mngr.save(done, args=ocp.args.StandardSave(state))
    mngr.wait_until_finished()
    mngr.close()
    if metrics:
        metrics["compiled_step_variants"] = int(step_fn._cache_size())
    return jax.device_get(state.params), metrics


def _check_resumable(saved: TrainConfig, config: TrainConfig, workdir) -> None:
    """A resumed run keeps the seed (the data order) and the learning-rate schedule it was trained on (a
    constant rate allows more steps; a decay's horizon must stay where it was)."""
    if saved.seed != config.seed:
        raise ValueError(f"the checkpoint in {workdir} was trained with seed {saved.seed}, not {config.seed}")
    if saved.lr_schedule != config.lr_schedule:
        raise ValueError(f"the checkpoint in {workdir} was trained with the {saved.lr_schedule!r} learning-rate "
                         f"schedule, not {config.lr_schedule!r}")
    if saved.lr_schedule == "cosine" and saved.schedule_horizon != config.schedule_horizon:
        raise ValueError(
            f"the checkpoint in {workdir} decays its learning rate until step {saved.schedule_horizon}, this run "
            f"until step {config.schedule_horizon}; set decay_steps={saved.schedule_horizon} to continue the same schedule"
        )


def _truncate_metrics(path: Path, step: int) -> None:
    """Drop metric lines past ``step`` (written after the checkpoint a resumed run starts from)."""
    if not path.exists():
        return
    keep = [ln for ln in path.read_text().splitlines() if ln.strip() and json.loads(ln).get("step", 0) <= step]
    path.write_text("".join(ln + "\n" for ln in keep))


def workdir_config(workdir, model: str | None = None) -> dict:
    """The ``config.json`` a training run saved in ``workdir`` (everything needed to rebuild its model);
    with ``model``, an error unless the run trained that model (``contact_net``, ``manifold``, ...)."""
    path = Path(workdir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{workdir}: not a training workdir (no config.json) and not a .msgpack file")
    meta = json.loads(path.read_text())
    if model is not None:
        from .io.storage import expect_model

        expect_model(meta, workdir, model)
    return meta


def restore_params(workdir, template_params, step=None):
    """The parameters of the latest checkpoint in ``workdir`` (or of ``step``), with ``template_params``
    (arrays or ``jax.ShapeDtypeStruct``) for structure and dtypes."""
    import orbax.checkpoint as ocp

    workdir = Path(workdir).absolute()
    # one manager for the metadata and the partial restore (PyTree is the format the standard handler writes)
    mngr = ocp.CheckpointManager(workdir / "checkpoints", options=ocp.CheckpointManagerOptions(create=False),
                                 item_handlers=ocp.PyTreeCheckpointHandler())
    if step is None:
        step = mngr.latest_step()
        if step is None:
            mngr.close()
            raise FileNotFoundError(f"no checkpoint in {workdir / 'checkpoints'}")
    elif step not in mngr.all_steps():
        kept = sorted(mngr.all_steps())
        mngr.close()
        raise FileNotFoundError(f"no checkpoint of step {step} in {workdir / 'checkpoints'} (kept: {kept})")
    # the checkpoint's own parameter tree, from its metadata, must be the template's
    tree = mngr.item_metadata(step).tree.get("params", {})
    got = {jax.tree_util.keystr(k): tuple(m.shape) for k, m in jax.tree_util.tree_leaves_with_path(tree)}
    want = {jax.tree_util.keystr(k): tuple(np.shape(t)) for k, t in jax.tree_util.tree_leaves_with_path(template_params)}
    if got != want:
        mngr.close()
        bad = sorted(set(want) ^ set(got)) or [k for k in want if want[k] != got[k]]
        raise ValueError(f"the checkpoint of step {step} in {workdir / 'checkpoints'} does not hold this model's "
                         f"parameters ({len(bad)} differ; first params{bad[0]}: this model's {want.get(bad[0])}, "
                         f"the checkpoint's {got.get(bad[0])})")
    # then the parameters alone, not the optimiser's state beside them (for the tiny generator's checkpoint
    # 191 of its 576 arrays)
    item = {"params": jax.tree_util.tree_map(lambda t: jax.ShapeDtypeStruct(np.shape(t), t.dtype), template_params)}
    restore_args = jax.tree_util.tree_map(lambda _: ocp.RestoreArgs(restore_type=np.ndarray), item)
    try:
        restored = mngr.restore(step, args=ocp.args.PyTreeRestore(item=item, restore_args=restore_args, partial_restore=True))
    finally:
        mngr.close()
    params = restored["params"]
    return jax.tree_util.tree_map(lambda t, v: np.asarray(v, dtype=t.dtype), template_params, params), step
