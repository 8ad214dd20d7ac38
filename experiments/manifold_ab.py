"""A short A/B of `cpu` manifold settings on the Bandai training windows (training loss only).

    python experiments/manifold_ab.py base 300
    python experiments/manifold_ab.py nodrop 300

Prints the wall time and the last logged reconstruction losses. The 300-step comparison that set the
`cpu` configuration's dropout to 0 is in experiments/results/manifold/attempts/sequence-cpu-dropout-ab/result.txt
("sin" there was a sinusoidal positional encoding, since removed: it did not help).
"""

import dataclasses
import sys
import tempfile
import time

from jaxcontact import datasets as D
from jaxcontact.manifold import CONFIGS as PRESETS
from jaxcontact.manifold import train_manifold

CHANGES = {"base": {"dropout": 0.1}, "nodrop": {"dropout": 0.0}}


def main():
    name, steps = sys.argv[1], int(sys.argv[2])
    cfg = PRESETS["cpu"]
    cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, **CHANGES[name]),
                              train=dataclasses.replace(cfg.train, steps=steps, log_every=50, checkpoint_every=10**6))
    ds = D.build_dataset([D.mocap_dir() / "bandai-namco-1", D.mocap_dir() / "bandai-namco-2"], cfg.data)
    t = time.time()
    log = []
    with tempfile.TemporaryDirectory() as w:
        train_manifold(ds, w, cfg, callback=lambda s, m: log.append((s, round(m["reconstruction"], 4))))
    print(name, round(time.time() - t), log[-6:], flush=True)


if __name__ == "__main__":
    main()
