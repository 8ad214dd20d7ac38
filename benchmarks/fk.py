"""Forward-kinematics throughput: jitted level-by-level FK against a per-joint numpy loop.

    python benchmarks/fk.py [--batch 64] [--frames 120] [--repeats 20]

Uses 64 windows of 120 frames cut from the bundled 100STYLE clip (23 joints). Prints compile time,
steady-state time per call and joint-frames per second for both, and their ratio.
"""

import argparse
import time
from pathlib import Path

import jax
import numpy as np

from jaxcontact import load_bvh
from jaxcontact.core.rotations import np_mul, np_rotate
from jaxcontact.core.skeleton import forward_kinematics

CLIP = Path(__file__).resolve().parents[1] / "jaxcontact" / "data" / "clips" / "Neutral_FW_first300.bvh.gz"


def numpy_fk(parents, q, t):
    gq = np.empty_like(q)
    gp = np.empty_like(t)
    for j, p in enumerate(parents):
        if p < 0:
            gq[..., j, :], gp[..., j, :] = q[..., j, :], t[..., j, :]
        else:
            gq[..., j, :] = np_mul(gq[..., p, :], q[..., j, :])
            gp[..., j, :] = gp[..., p, :] + np_rotate(gq[..., p, :], t[..., j, :])
    return gq, gp


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()

    m = load_bvh(CLIP)
    starts = np.linspace(0, m.num_frames - args.frames, args.batch).astype(int)
    q = np.stack([m.rotations[s : s + args.frames] for s in starts]).astype(np.float32)
    t = np.stack([m.translations[s : s + args.frames] for s in starts]).astype(np.float32)
    parents = m.skeleton.parents
    jf = args.batch * args.frames * len(parents)

    t0 = time.perf_counter()
    compiled = forward_kinematics.lower(parents, q, t).compile()
    compile_s = time.perf_counter() - t0
    qd, td = jax.device_put(q), jax.device_put(t)
    jax.block_until_ready(compiled(qd, td))
    t0 = time.perf_counter()
    for _ in range(args.repeats):
        out = compiled(qd, td)
    jax.block_until_ready(out)
    jax_s = (time.perf_counter() - t0) / args.repeats

    numpy_fk(parents, q, t)
    t0 = time.perf_counter()
    for _ in range(args.repeats):
        ref = numpy_fk(parents, q, t)
    np_s = (time.perf_counter() - t0) / args.repeats
    err = float(np.abs(np.asarray(out[1]) - ref[1]).max())

    print(f"device: {jax.devices()[0].device_kind} ({jax.default_backend()}), float32")
    print(f"batch {args.batch} clips x {args.frames} frames x {len(parents)} joints = {jf:,} joint-frames")
    print(f"jax jit FK   compile {compile_s * 1e3:8.1f} ms   call {jax_s * 1e3:8.3f} ms   {jf / jax_s / 1e6:8.2f} M joint-frames/s")
    print(f"numpy loop   call {np_s * 1e3:8.3f} ms   {jf / np_s / 1e6:8.2f} M joint-frames/s")
    print(f"speed-up     {np_s / jax_s:.1f}x   (max |difference| {err:.2e} cm)")


if __name__ == "__main__":
    main()
