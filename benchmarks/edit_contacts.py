"""Eq. 6 contact editing on a 4 s clip: compile time and warm solve time of ``control.edit_contacts``.

    python benchmarks/edit_contacts.py [--frames 120] [--repeats 5]

The first 120 frames (4 s at 30 fps) of the bundled walk, legs switched, the bundled f_δ and manifold, the
default solve (Levenberg-Marquardt from the shifted start). Compile time is the first call's minus a warm
call's; the warm time is the median of ``--repeats`` calls (solve and decode), with the solver's steps.
Run it alone: the figures are wall-clock seconds on whatever else the machine is doing.
"""

import argparse
import time
from pathlib import Path

import jax
import numpy as np

import jaxcontact as jc
from jaxcontact import control

CLIP = Path(__file__).resolve().parents[1] / "jaxcontact" / "data" / "clips" / "dataset-2_walk_normal_001.bvh.gz"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    clip = jc.encode_motion(jc.load_bvh(CLIP))
    m, f = jc.load_manifold(), jc.load_fdelta()
    x, h = clip.features[: args.frames], clip.hip[: args.frames]
    target = control.switch_legs(clip.contacts[: args.frames])

    def call():
        t = time.perf_counter()
        out = control.edit_contacts(m, f, x, h, target)
        jax.block_until_ready(out)
        return time.perf_counter() - t, out

    first, _ = call()
    times, steps = [], []
    for _ in range(args.repeats):
        t, out = call()
        times.append(t)
        steps.append(int(out[3].steps))
    warm = float(np.median(times))
    rep = out[3]
    print(f"device: {jax.devices()[0].device_kind} ({jax.default_backend()}), {args.frames} frames, legs switched")
    print(f"compile {first - warm:.2f} s | warm solve + decode {warm:.3f} s (median of {args.repeats}, "
          f"min {min(times):.3f}) | {int(np.median(steps))} LM steps | {control.RESULT_NAMES[int(rep.result)]}, "
          f"f_δ agreement {float(rep.agreement):.3f}")


if __name__ == "__main__":
    main()
