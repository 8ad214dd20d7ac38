"""A whole contact edit as a user runs it: ``jaxcontact.edit_motion`` on a bundled walk, first and warm calls.

    python benchmarks/edit_motion.py [--seconds 10] [--edit add-steps-1] [--objective fdelta feet] [--repeats 2] [--feet-stop]

The bundled held-out walk ``dataset-2_walk_normal_001`` (cut to ``--seconds``), the bundled manifold and f_δ,
the edit's default solve, no baselines. Prints per objective the first call (compiles included) and the
median warm call: load-free wall time of the solve, the decode onto the file's skeleton and the labelling of
the written animation, with whether the edit is realised. Run it alone: the figures are wall-clock seconds
on whatever else the machine is doing.
"""

import argparse
import functools
import time
from pathlib import Path

import jax
import numpy as np

import jaxcontact as jc
from jaxcontact import control

CLIP = Path(__file__).resolve().parents[1] / "jaxcontact" / "data" / "clips" / "dataset-2_walk_normal_001.bvh.gz"
EDITS = {"add-steps-1": functools.partial(control.add_steps, n=1), "switch-legs": control.switch_legs,
         "remove-steps-1": functools.partial(control.remove_steps, n=1)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--edit", choices=tuple(EDITS), default="add-steps-1")
    ap.add_argument("--objective", nargs="+", choices=jc.pipeline.OBJECTIVES, default=list(jc.pipeline.OBJECTIVES))
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--feet-stop", action="store_true", help="stop the feet solve once the edit is realised")
    args = ap.parse_args()
    motion = jc.load_bvh(CLIP)
    n = min(motion.num_frames, int(round(args.seconds * motion.fps)))
    motion = motion.replace(rotations=motion.rotations[:n], translations=motion.translations[:n])
    m, f = jc.load_manifold(), jc.load_fdelta()
    print(f"device: {jax.devices()[0].device_kind} ({jax.default_backend()}), {n / motion.fps:.1f} s walk, {args.edit}")
    for objective in args.objective:
        times = []
        for _ in range(1 + args.repeats):
            t = time.perf_counter()
            _, res = jc.edit_motion(motion, EDITS[args.edit], model=m, fdelta=f, objective=objective, baselines=False,
                                    feet_stop=args.feet_stop)
            times.append(time.perf_counter() - t)
        print(f"{objective:>7}: first call {times[0]:.1f} s | warm {float(np.median(times[1:])):.2f} s (median of "
              f"{args.repeats}) | realised {res.realised} ({res.events_realised} of {len(res.events)} events) | "
              f"Eq. 6 {res.solver['steps']} steps" + (f", feet {res.solver['feet_steps']} steps" if objective == "feet" else ""))


if __name__ == "__main__":
    main()
