"""Runs a tiny f_δ training in its own process (used by test_train.py).

    python tests/train_helper.py WORKDIR CACHE STEPS [--resume] [--slow] [--save PARAMS.npz]
"""

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from jaxcontact import datasets as D  # noqa: E402
from jaxcontact.fdelta import ContactTrainConfig, train_contact  # noqa: E402
from jaxcontact.nn.contact_net import ContactNetConfig  # noqa: E402
from jaxcontact.training import TrainConfig  # noqa: E402

CLIPS = ROOT / "jaxcontact" / "data" / "clips"


def tiny_config(steps):
    return ContactTrainConfig(
        train=TrainConfig(steps=steps, batch_size=8, learning_rate=1e-3, weight_decay=1e-2, checkpoint_every=5,
                          log_every=1, keep_checkpoints=2),
        model=ContactNetConfig(channels=8),
        data=D.DatasetConfig(window=32, stride=16),
    )


def main():
    workdir, cache, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
    cfg = tiny_config(steps)
    src = D.discover([CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"])
    ds = D.build_dataset(sources=src, config=cfg.data, cache=cache)
    slow = "--slow" in sys.argv
    cb = (lambda step, m: time.sleep(0.3)) if slow else None
    model = train_contact(ds, workdir, cfg, resume="--resume" in sys.argv, callback=cb)
    if "--save" in sys.argv:
        out = sys.argv[sys.argv.index("--save") + 1]
        import jax

        leaves = jax.tree_util.tree_leaves(model.params)
        np.savez(out, *[np.asarray(x) for x in leaves], compiled=model.info["last_metrics"]["compiled_step_variants"])
    print("done", flush=True)


if __name__ == "__main__":
    main()
