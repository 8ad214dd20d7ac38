"""Retargeting a clip onto the model's skeleton and back, as the model commands do for a foreign skeleton.

    python benchmarks/retarget.py [--seconds 10] [--repeats 3] [--batch 8]

The bundled 100STYLE clip (60 fps, 23 joints), repeated in time to ``--seconds``: ``retarget`` (matching,
preparing, resampling to 30 fps, the jitted retarget) and ``Retargeting.back`` (the model's change carried
onto the file's rig at 60 fps) with the retargeted motion as the model's output. Prints the first call
(compiles included) and the median warm call of each, then the jitted array function alone, one clip and
``--batch`` clips at once (``jax.vmap``), per clip. Run it alone: the figures are wall-clock seconds.
"""

import argparse
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import jaxcontact as jc
from jaxcontact.core.skeleton_map import match_skeleton
from jaxcontact.representation.prepare import resample
from jaxcontact.representation.retarget import onto_model_rotations, retarget

CLIP = Path(__file__).resolve().parents[1] / "jaxcontact" / "data" / "clips" / "Neutral_FW_first300.bvh.gz"


def timed(fn, repeats):
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    warm = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        warm.append(time.perf_counter() - t0)
    return out, first, float(np.median(warm))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--batch", type=int, default=8)
    a = ap.parse_args()
    m = jc.load_bvh(CLIP)
    n = int(round(a.seconds * m.fps))
    reps = -(-n // m.num_frames)
    m = m.replace(rotations=np.concatenate([m.rotations] * reps)[:n], translations=np.concatenate([m.translations] * reps)[:n])
    model = jc.load_manifold().skeleton
    mm = match_skeleton(model)
    r, first, warm = timed(lambda: retarget(m, model, mm), a.repeats)
    print(f"{a.seconds:g} s clip ({n} frames at {m.fps:g} fps, {m.num_joints} joints) onto the model: "
          f"first {first:.2f} s, warm {warm:.3f} s")
    _, first, warm = timed(lambda: r.back(r.onto), a.repeats)
    print(f"back onto the file's rig: first {first:.2f} s, warm {warm:.3f} s")
    gq, gp = (jnp.asarray(x) for x in resample(r.prepared, 30.0).global_transforms())
    one = jax.jit(onto_model_rotations)
    _, first, warm = timed(lambda: jax.block_until_ready(one(r.plan, gq, gp)), a.repeats)
    print(f"onto_model_rotations, one clip of {gq.shape[0]} frames: first {first:.2f} s, warm {1e3 * warm:.1f} ms")
    many = jax.jit(jax.vmap(onto_model_rotations, in_axes=(None, 0, 0)))
    bq, bp = jnp.stack([gq] * a.batch), jnp.stack([gp] * a.batch)
    _, first, warm = timed(lambda: jax.block_until_ready(many(r.plan, bq, bp)), a.repeats)
    print(f"the same, {a.batch} clips in one call: first {first:.2f} s, warm {1e3 * warm:.1f} ms "
          f"({1e3 * warm / a.batch:.2f} ms a clip)")


if __name__ == "__main__":
    main()
