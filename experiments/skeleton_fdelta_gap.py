"""Why other skeletons' walks lose their contacts in the Bandai-Namco models (issue "Bring your own skeleton").

    python experiments/skeleton_fdelta_gap.py

``experiments/skeletons.py`` finds the retargeted walks carrying their own contact labels (P/R 1.00) while
f_δ reads other contacts from their hips. This asks whether that is a difference of scale or of timing that
a retargeting step could undo, or the walkers' hip → contact relationship itself. For Bandai-Namco walks (the
bundled clips, held out of training or not) and the Xia/CMU and 100STYLE walks of ``../shared/mocap``, each
retargeted onto the model's skeleton: the hip's forward-speed oscillation (the std of the ground speed about
its 0.6 s moving average, over the mean speed); f_δ's per-frame agreement with the walk's own labels, with the
hip's fast part (what its 31-frame moving average leaves) scaled by 0.7 to 2.5; and the agreement with f_δ's
contacts shifted by −8 to +8 frames. Writes ``experiments/results/skeletons/fdelta_gap.json``.
"""

import numpy as np
from common import RESULTS, ROOT, write_json

import jaxcontact as jc
from jaxcontact.fdelta import predict
from jaxcontact.metrics import contact_precision_recall
from jaxcontact.pipeline import onto_model
from jaxcontact.transfer.hip_parts import slow_part

MOCAP = ROOT.parent / "shared" / "mocap"
CLIPS = ROOT / "jaxcontact" / "data" / "clips"
WALKS = {"bandai dataset-2 normal 001": CLIPS / "dataset-2_walk_normal_001.bvh.gz",
         "bandai dataset-1 normal 001": CLIPS / "dataset-1_walk_normal_001.bvh.gz",
         "xia neutral 01": MOCAP / "xia-cmu" / "neutral_01_000.bvh",
         "xia neutral 16": MOCAP / "xia-cmu" / "neutral_16_000.bvh",
         "xia strutting 01": MOCAP / "xia-cmu" / "strutting_01_000.bvh",
         "xia old 13": MOCAP / "xia-cmu" / "old_13_000.bvh",
         "100style neutral forward walk": MOCAP / "100style-excerpt" / "Neutral_FW.bvh"}
SCALES = (0.7, 1.0, 1.5, 2.0, 2.5)
LAGS = tuple(range(-8, 9, 2))


def speed_oscillation(hip, fps=30):
    speed = np.hypot(hip[:, 0], hip[:, 1]) * fps
    k = int(0.6 * fps)
    avg = np.convolve(speed, np.ones(k) / k, mode="same")[k:-k]
    return float((speed[k:-k] - avg).std() / avg.mean())


def main() -> None:
    m, f = jc.load_manifold(), jc.load_fdelta()
    rows = {}
    for name, path in WALKS.items():
        on = onto_model(jc.load_bvh(path), m, str(path))
        hip = np.asarray(on.clip.hip, np.float64)
        truth = np.asarray(on.clip.contacts).astype(bool)
        slow = np.asarray(slow_part(hip[None], 31))[0]
        scaled = {}
        for a in SCALES:
            p = np.asarray(predict(f, (slow + a * (hip - slow)).astype(np.float32))) > 0.5
            r = contact_precision_recall([p], [truth])
            scaled[f"{a:g}"] = {"frames_agree": float((p == truth).mean()), "precision": r.precision, "recall": r.recall}
        p = np.asarray(predict(f, hip.astype(np.float32))) > 0.5
        lagged = {}
        for lag in LAGS:
            a, b = (p[lag:], truth[:len(truth) - lag]) if lag >= 0 else (p[:lag], truth[-lag:])
            lagged[str(lag)] = float((a == b).mean())
        best = max(lagged, key=lagged.get)
        rows[name] = {"retargeted": bool(on.retargeted), "frames": int(len(hip)), "speed_oscillation": speed_oscillation(hip),
                      "fast_part_scaled": scaled, "frames_agree_by_lag": lagged, "best_lag": int(best)}
        r = rows[name]
        print(f"{name:32s} {'retargeted' if r['retargeted'] else 'own rig':10s} {r['frames']:4d} frames  osc "
              f"{r['speed_oscillation']:.3f}  agree " + " ".join(f"x{k} {v['frames_agree']:.2f}" for k, v in scaled.items())
              + f"  best lag {best} ({lagged[best]:.2f} vs {lagged['0']:.2f})")
    write_json(RESULTS / "skeletons" / "fdelta_gap.json",
               {"about": __doc__.strip().splitlines()[0], "command": "python experiments/skeleton_fdelta_gap.py",
                "scales": list(SCALES), "lags": list(LAGS), "rows": rows})


if __name__ == "__main__":
    main()
