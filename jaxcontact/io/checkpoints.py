"""Training checkpoints: one home for reading and writing them (orbax, imported only when a checkpoint is
touched, so that loading a bundled model for inference never imports it).

A training *workdir* holds ``checkpoints/`` (orbax, one folder per kept step), ``config.json`` (everything
needed to rebuild the model: the training settings, the model's configuration and statistics) and
``metrics.jsonl``. :class:`Checkpoints` is what :func:`jaxcontact.training.fit` saves and resumes through;
:func:`workdir_config` and :func:`restore_params` are what the models' ``load`` read a workdir with.
"""

from __future__ import annotations

import json
from pathlib import Path

import jax
import numpy as np

__all__ = ["Checkpoints", "workdir_config", "restore_params"]


class Checkpoints:
    """The checkpoints of one workdir, opened for training (created if absent; ``keep`` most recent kept;
    each save synchronous, so a step that returned is on disk)."""

    def __init__(self, workdir, keep: int):
        import orbax.checkpoint as ocp

        self._ocp = ocp
        options = ocp.CheckpointManagerOptions(max_to_keep=keep, save_interval_steps=1, create=True,
                                               enable_async_checkpointing=False, cleanup_tmp_directories=True)
        self.folder = Path(workdir).absolute() / "checkpoints"
        self._mngr = ocp.CheckpointManager(self.folder, options=options)

    def latest_step(self) -> int | None:
        return self._mngr.latest_step()

    def restore(self, step: int, like):
        """The whole saved state of ``step`` (optimiser included), shaped as ``like``."""
        abstract = jax.tree_util.tree_map(self._ocp.utils.to_shape_dtype_struct, like)
        return self._mngr.restore(step, args=self._ocp.args.StandardRestore(abstract))

    def save(self, step: int, state) -> None:
        self._mngr.save(step, args=self._ocp.args.StandardSave(state))

    def close(self) -> None:
        self._mngr.wait_until_finished()
        self._mngr.close()


def workdir_config(workdir, model: str | None = None) -> dict:
    """The ``config.json`` a training run saved in ``workdir`` (everything needed to rebuild its model);
    with ``model``, an error unless the run trained that model (``contact_net``, ``manifold``, ...)."""
    path = Path(workdir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{workdir}: not a training workdir (no config.json) and not a .msgpack file")
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON ({e})") from None
    if model is not None:
        from .storage import expect_model

        expect_model(meta, workdir, model)
    return meta


def restore_params(workdir, template_params, step=None):
    """The parameters of the latest checkpoint in ``workdir`` (or of ``step``), with ``template_params``
    (arrays or ``jax.ShapeDtypeStruct``) for structure and dtypes; ``(params, step)``."""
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
