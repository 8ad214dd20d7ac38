"""A first look at Eq. 6 contact editing on a bundled 4 s walk (the first 120 frames of
dataset-2_walk_normal_001): switch the legs, then read the contact labels of the written animation. Rows:
the paper's problem (ĥ free per frame, ``smoothing`` 0) at four (λ, σ), and smooth hip changes (``smoothing``
3 and 6 frames, this project's departure). Not the issue's experiment (held-out walks, a sweep on validation
clips): a probe of where the pipeline stands.

    python experiments/control_first_look.py

Writes experiments/results/control/first-look/result.json.
"""

import time

import jax.numpy as jnp
import numpy as np
from common import ROOT, record_run, run_dir, write_json

import jaxcontact as jc
from jaxcontact import control
from jaxcontact.manifold import decoded_motion
from jaxcontact.metrics import contact_precision_recall, trajectory_error
from jaxcontact.representation.clip import encode_motion


def main():
    src = jc.encode_motion(jc.load_bvh(ROOT / "jaxcontact" / "data" / "clips" / "dataset-2_walk_normal_001.bvh.gz"))
    m, f = jc.load_manifold(), jc.load_fdelta()
    mo = src.motion.replace(rotations=src.motion.rotations[:120], translations=src.motion.translations[:120])
    clip = encode_motion(mo, src.profile)
    target = control.switch_legs(clip.contacts.astype(np.float32))
    rows = []
    out_dir = run_dir("control", "first-look")
    settings = [(0.0, lam, sigma) for lam in (1e-3, 1e-1) for sigma in (1e-2, 1e-4)] + [(3.0, 1e-1, 1e-2), (6.0, 1e-1, 1e-2)]
    for smoothing, lam, sigma in settings:
        if True:
            t = time.perf_counter()
            feats, h_hat, pred, rep = control.edit_contacts(m, f, clip.features, clip.hip, target, lam, sigma,
                                                            smoothing=smoothing, max_steps=100)
            feats = np.asarray(feats)
            seconds = time.perf_counter() - t
            motion = decoded_motion(m, clip, feats, np.asarray(h_hat))
            written = encode_motion(motion, clip.profile)
            lab = contact_precision_recall([written.contacts], [target.astype(bool)])
            fd = contact_precision_recall([np.asarray(pred)], [target.astype(bool)])
            xz, _ = trajectory_error(written.encoded.root_pos, written.encoded.root_yaw, clip.encoded.root_pos,
                                     clip.encoded.root_yaw)
            rows.append({"smoothing": smoothing, "lam": lam, "sigma": sigma, "seconds_incl_compile": round(seconds, 2), "steps": int(rep.steps),
                         "result": control.RESULT_NAMES[int(rep.result)], "agreement": float(rep.agreement),
                         "fdelta_precision": fd.precision, "fdelta_recall": fd.recall,
                         "label_precision": lab.precision, "label_recall": lab.recall, "xz_cm": xz,
                         "mean_abs_hip_change": [float(v) for v in jnp.abs(h_hat - clip.hip).mean(0)]})
            print(rows[-1], flush=True)
    result = {"command": "python experiments/control_first_look.py", "clip": "dataset-2_walk_normal_001, frames 0-119",
              "edit": "switch legs", "max_steps": 100, "rows": rows}
    write_json(out_dir / "result.json", result)
    record_run("control", "first-look", status="study", command=result["command"],
               recipe="Eq. 6 switch-legs edit of one bundled 4 s walk, the paper's per-frame problem at four (λ, σ) "
                      "and smooth hip changes: f_δ's states against the labels of the written animation")


if __name__ == "__main__":
    main()
