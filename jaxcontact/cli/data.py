"""The ``dataset`` command and the dataset helpers of the training and evaluation commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .progress import StageProgress, print_result

__all__ = ["cmd_dataset", "build_dataset", "saved_data_config"]


def build_dataset(args, cfg, quiet=False):
    """``args.data`` (folders or files) and ``args.dataset`` into a dataset, with a progress bar."""
    from .. import datasets

    prog = StageProgress(not quiet)
    try:
        return datasets.build_dataset(args.data, cfg, dataset=args.dataset, progress=prog)
    finally:
        prog.close()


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

    cfg = datasets.DatasetConfig(window=args.window, stride=args.stride, seed=args.seed,
                                 joints="motion_puzzle" if args.motion_puzzle_joints else None)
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
