"""Every shared clip through the checks the test suite runs on a sample: BVH write/read round trip (float64),
forward kinematics against the independent reader in tests/bvh_reference.py (float64 and float32), and the
three reconstruction modes against that reader's positions.

    python experiments/check_all_clips.py [--sets bandai-namco-1 bandai-namco-2 xia-cmu 100style-excerpt bundled]

``bundled`` is the package's own clips (jaxcontact/data/clips), each in the three modes at the suite's
fixture tolerance (2e-3 cm; the suite runs 10 of those 15 clip-mode pairs).

Writes experiments/results/representation/all-clips/result.json (the worst error of each check per set and
the clip it came from) and exits non-zero when a check exceeds the suite's tolerance.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import jax
import numpy as np
from common import ROOT, record_run, run_dir, write_json

sys.path.insert(0, str(ROOT / "tests"))
import bvh_reference  # noqa: E402  (the test suite's independent reader)

from jaxcontact import datasets as D  # noqa: E402
import jaxcontact as jc  # noqa: E402
from jaxcontact import load_bvh, save_bvh  # noqa: E402
from jaxcontact.core.profiles import detect_profile  # noqa: E402
from jaxcontact.representation.clip import decode_clip, encode_motion  # noqa: E402

# the suite's tolerances
LIMITS = {"round_trip": 1e-5, "fk64": 1e-9, "fk32": 1e-3, "reconstruction_cm": 5e-3}
BUNDLED_LIMITS = {**LIMITS, "reconstruction_cm": 2e-3}
BUNDLED = ROOT / "jaxcontact" / "data" / "clips"


def check(path: Path, reconstruct: bool, tmp: Path) -> dict:
    text = bvh_reference.read_text(path)
    ref = bvh_reference.fk(text)
    m = load_bvh(path)
    out = {}
    with jax.enable_x64(True):
        gp64 = m.global_positions()
        save_bvh(tmp / "rt.bvh", m)
        back = load_bvh(tmp / "rt.bvh")
        out["round_trip"] = float(np.abs(back.global_positions() - gp64).max())
    out["fk64"] = float(np.abs(gp64 - ref).max())
    out["fk32"] = float(np.abs(m.global_positions() - ref).max())
    if reconstruct:
        names, _, _, _, _, frame_time = bvh_reference.parse(text)
        step = int(round(1 / frame_time / 30))
        scale = detect_profile(m.skeleton).scale
        ref30 = ref[::step] * scale
        clip = encode_motion(m)
        worst = 0.0
        for mode in ("rotation", "position", "velocity"):
            r = decode_clip(clip, jc.InferenceRules(mode=mode))
            cols = [names.index(n) for n in r.skeleton.names]
            worst = max(worst, float(np.linalg.norm(r.global_positions() * scale - ref30[:, cols], axis=-1).max()))
        out["reconstruction_cm"] = worst
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sets", nargs="+", default=["bandai-namco-1", "bandai-namco-2", "xia-cmu", "100style-excerpt", "bundled"])
    args = ap.parse_args()
    mocap = D.mocap_dir()
    t0 = time.time()
    result, failed = {"command": "python experiments/check_all_clips.py", "limits": LIMITS,
                      "bundled_limits": BUNDLED_LIMITS, "sets": {}}, []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.sets:
            folder, limits = (BUNDLED, BUNDLED_LIMITS) if name == "bundled" else (mocap / name, LIMITS)
            files = sorted(p for p in folder.rglob("*") if p.name.endswith((".bvh", ".bvh.gz")))
            if not files:
                sys.exit(f"no BVH files under {folder}")
            worst = {}
            for f in files:
                for k, v in check(f, name != "xia-cmu", Path(tmp)).items():
                    if k not in worst or v > worst[k][0]:
                        worst[k] = (v, f.name)
            result["sets"][name] = {"clips": len(files), **{k: {"worst": v, "clip": c} for k, (v, c) in worst.items()}}
            for k, (v, c) in worst.items():
                print(f"{name:18s} {k:18s} worst {v:.2e} ({c})" + ("  OVER THE LIMIT" if v > limits[k] else ""))
                if v > limits[k]:
                    failed.append((name, k, c))
    result["seconds"] = round(time.time() - t0, 1)
    result["passed"] = not failed
    write_json(run_dir("representation", "all-clips") / "result.json", result)
    record_run("representation", "all-clips", status="study", command=result["command"],
               recipe="every shared clip: BVH round trip, FK against an independent reader, the three reconstruction modes")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
