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

from .core.train_config import LR_SCHEDULES, TrainConfig  # noqa: F401  (re-exported: the trainer's settings)
from .io.checkpoints import Checkpoints, restore_params, workdir_config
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

    mngr = Checkpoints(workdir, keep=config.keep_checkpoints)
    metrics_path = workdir / "metrics.jsonl"
    latest = mngr.latest_step()
    if (latest is not None) != bool(resume):
        mngr.close()
    if latest is not None and not resume:
        raise FileExistsError(f"{workdir} already has checkpoints (latest step {latest}); pass resume to continue")
    if resume:
        if latest is None:
            raise FileNotFoundError(f"no checkpoint to resume from in {workdir / 'checkpoints'}")
        _check_resumable(TrainConfig(**json.loads((workdir / "config.json").read_text())["train"]), config, workdir)
        state = mngr.restore(latest, like=state)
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
                good = mngr.latest_step()
                mngr.close()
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
                mngr.save(done, state)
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
