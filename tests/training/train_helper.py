"""Runs a tiny f_δ training in its own process (used by test_training.py).

    python tests/training/train_helper.py WORKDIR CACHE STEPS [--resume] [--die-at N] [--save PARAMS.npz]

Prints one JSON line: the steps this process ran, the device count and the compiled step variants.
``--die-at N`` kills the process with SIGKILL right after step N (its checkpoint of step N, if any, is
not written yet: the checkpoint comes after the step's callback), a crash at a known point.
"""

import json
import os
import signal
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import jax  # noqa: E402

from jaxcontact import datasets as D  # noqa: E402
from jaxcontact.fdelta import CONFIGS, train_contact  # noqa: E402

CLIPS = ROOT / "jaxcontact" / "data" / "clips"


def main():
    workdir, cache, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
    cfg = CONFIGS["tiny"]
    cfg = cfg.__class__(**{**cfg.__dict__, "train": cfg.train.__class__(**{**cfg.train.__dict__, "steps": steps})})
    src = D.discover([CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"])
    ds = D.build_dataset(sources=src, config=cfg.data, cache=cache)
    die_at = int(sys.argv[sys.argv.index("--die-at") + 1]) if "--die-at" in sys.argv else None
    ran = []

    def callback(step, metrics):
        ran.append(step)
        if step == die_at:
            print(json.dumps({"ran": ran, "devices": jax.device_count()}), flush=True)
            os.kill(os.getpid(), signal.SIGKILL)

    model = train_contact(ds, workdir, cfg, resume="--resume" in sys.argv, callback=callback)
    compiled = model.info["last_metrics"]["compiled_step_variants"]
    if "--save" in sys.argv:
        out = sys.argv[sys.argv.index("--save") + 1]
        np.savez(out, *[np.asarray(x) for x in jax.tree_util.tree_leaves(model.params)])
    print(json.dumps({"ran": ran, "devices": jax.device_count(), "compiled": compiled}), flush=True)


if __name__ == "__main__":
    main()
