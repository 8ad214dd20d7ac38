"""The ``dataset`` command and the dataset helpers of the training and evaluation commands."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .progress import StageProgress, StepReporter, print_result

__all__ = ["cmd_dataset", "build_dataset", "saved_data_config", "run_training", "training_start", "replace_checked"]


def build_dataset(args, cfg, quiet=False):
    """``args.data`` (folders or files) and ``args.dataset`` into a dataset, with a progress bar."""
    from .. import datasets

    prog = StageProgress(not quiet)
    try:
        return datasets.build_dataset(args.data, cfg, dataset=args.dataset, progress=prog)
    finally:
        prog.close()


def replace_checked(command: str, config, **overrides):
    """``config`` (a :class:`~jaxcontact.training.TrainConfig`, a :class:`~jaxcontact.datasets.DatasetConfig`)
    with the given fields replaced; a value it refuses (a step count below 1, a negative rate) is a usage error
    that names ``command``, before any data are read."""
    from . import UsageError

    try:
        return dataclasses.replace(config, **overrides)
    except ValueError as e:
        raise UsageError(f"{command}: {e}") from None


def run_training(args, data_config, steps: int, desc: str, keys, train):
    """Build the dataset of ``args`` with ``data_config``, then ``train(ds, report)`` under a step reporter
    of ``steps`` showing ``keys``; the dataset is returned (the workdir is named after training ends)."""
    ds = build_dataset(args, data_config)
    with StepReporter(steps, desc, keys) as report:
        train(ds, report)
    print(f"checkpoints and metrics in {args.workdir}")
    return ds


def training_start(args, command: str, load):
    """The trained model ``--init-from`` names, loaded by ``load`` and recorded with its path as given
    (``None`` without the flag); with ``--resume`` as well, a usage error names ``command``."""
    if args.init_from is None:
        return None
    if args.resume:
        from . import UsageError

        raise UsageError(f"{command}: --init-from starts a new run; --resume continues one (not both)")
    start = load(args.init_from)
    return dataclasses.replace(start, info={**start.info, "path": str(args.init_from)})


def saved_data_config(checkpoint):
    """The dataset configuration a training workdir was built with (defaults otherwise)."""
    from .. import datasets

    if checkpoint and (Path(checkpoint) / "config.json").is_file():
        from ..training import workdir_config

        saved = workdir_config(checkpoint).get("data_config")
        if saved:
            return datasets.DatasetConfig(**saved)
    return datasets.DatasetConfig()


def cmd_dataset(args) -> int:
    from .. import datasets

    cfg = replace_checked("dataset", datasets.DatasetConfig(), window=args.window, stride=args.stride,
                          seed=args.seed, joints="motion_puzzle" if args.motion_puzzle_joints else None)
    ds = build_dataset(args, cfg, quiet=args.json)
    summary = {
        "clips": ds.num_clips, "held_out_clips": int(ds.test.sum()), "frames": int(len(ds.features)),
        "windows": int(len(ds.windows)), "train_windows": int(len(ds.window_ids("train"))),
        "test_windows": int(len(ds.window_ids("test"))), "joints": len(ds.skeleton.names),
        "profile": ds.profile, "skipped_short_clips": len(ds.skipped),
        "stance_fraction": float(np.asarray(ds.contacts).mean()),
    }
    print_result(summary, args.json)
    return 0
