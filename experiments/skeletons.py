"""Other skeletons through the Bandai-Namco models (issue "Bring your own skeleton").

    python experiments/skeletons.py

For a CMU walk (Xia, in CMU units), the same walk as a centimetre copy, a Mixamo-named copy (with and
without ``mixamorig:``) and a 100STYLE walk: ``jaxcontact.project_motion`` and ``jaxcontact.transfer_motion``
(a Bandai-Namco elderly walk as style), each written on the file's own rig, and the 100STYLE walk restyled by
a Xia walk (three skeletons in one call). Per output: contacts of the
written animation against the input's (labels on each rig in its own units), the path's distance from the
input's (per frame, cm and as a share of the body's height), the foot skating Fv of output and input, and
whether the output keeps the input's joints, channels and frame rate. Beside them, the contacts f_δ reads
from the retargeted input's hip and the labels of the retargeted input itself, both against the input's
labels: where the contacts are lost (in retargeting, or in the models' reading of the hip). Writes
``experiments/results/skeletons/result.json``.
"""

import tempfile
import time
from pathlib import Path

import numpy as np
from common import RESULTS, ROOT, write_json

import jaxcontact as jc
from jaxcontact.core.skeleton import Skeleton
from jaxcontact.core.skeleton_map import match_skeleton, rest_positions
from jaxcontact.metrics import contact_precision_recall, foot_skating
from jaxcontact.representation.clip import encode_motion

MOCAP = ROOT.parent / "shared" / "mocap"
STYLE = ROOT / "jaxcontact" / "data" / "clips" / "dataset-2_walk_elderly_012.bvh.gz"
XIA_STYLE = MOCAP / "xia-cmu" / "sexy_01_000.bvh"


def renamed(m, rename):
    s = m.skeleton
    return m.replace(skeleton=Skeleton(tuple(rename(n) for n in s.names), s.parents, s.offsets, s.end_sites))


def inputs(tmp: Path) -> dict:
    cmu = jc.load_bvh(MOCAP / "xia-cmu" / "neutral_01_000.bvh")
    off = np.asarray(cmu.skeleton.offsets, np.float64)
    cm = cmu.replace(skeleton=Skeleton(cmu.skeleton.names, cmu.skeleton.parents, off * 5.644,
                                       tuple((j, tuple(v * 5.644 for v in o)) for j, o in cmu.skeleton.end_sites)),
                     translations=np.asarray(cmu.translations) * 5.644)
    mix = {"LowerBack": "Spine", "Spine": "Spine1", "Spine1": "Spine2"}
    out = {"cmu (CMU units)": cmu, "cmu (cm copy)": cm,
           "mixamo names, prefix": renamed(cmu, lambda n: "mixamorig:" + mix.get(n, n)),
           "mixamo names": renamed(cmu, lambda n: mix.get(n, n)),
           "xia strutting walk": jc.load_bvh(MOCAP / "xia-cmu" / "strutting_01_000.bvh"),
           "100style forward walk": jc.load_bvh(MOCAP / "100style-excerpt" / "Neutral_FW.bvh")}
    for k, m in out.items():  # through a file, as a user would give them
        path = tmp / (k.replace(" ", "_").replace("(", "").replace(")", "").replace(",", "") + ".bvh")
        jc.save_bvh(path, m)
        out[k] = jc.load_bvh(path)
    return out


def fv(clip) -> float:
    """Foot skating of a clip's feet (cm, the clip's floor at y = 0), as experiments/edit_events.py measures it."""
    feet = list(clip.joint_index().feet)
    return foot_skating(np.asarray(clip.positions)[:, feet] - np.array([0.0, float(clip.encoded.floor), 0.0]))


def f_delta_reading(inp) -> dict:
    """f_δ's contacts read from the hip of the input retargeted onto the model, against the input's own labels:
    what the Bandai-Namco-trained hip → contact relationship makes of this walker's hip."""
    from jaxcontact.fdelta import predict
    from jaxcontact.pipeline import onto_model

    a = encode_motion(inp)
    c = onto_model(inp, jc.load_manifold()).clip
    p = np.asarray(predict(jc.load_fdelta(), np.asarray(c.hip, np.float32))) > 0.5
    r = contact_precision_recall([p], [a.contacts.astype(bool)])
    q = contact_precision_recall([c.contacts], [a.contacts.astype(bool)])
    return {"fdelta_precision": r.precision, "fdelta_recall": r.recall,
            "retargeted_labels_precision": q.precision, "retargeted_labels_recall": q.recall}


def judge(inp, out) -> dict:
    a, b = encode_motion(inp), encode_motion(out)
    c = contact_precision_recall([b.contacts], [a.contacts.astype(bool)])
    d = np.linalg.norm(a.encoded.root_pos[:, [0, 2]] - b.encoded.root_pos[:, [0, 2]], axis=-1)
    match = match_skeleton(inp.skeleton)
    p = rest_positions(inp.skeleton) * match.scale
    height = float(p[:, 1].max() - p[:, 1].min())
    fv_in, fv_out = fv(a), fv(b)
    return {"precision": c.precision, "recall": c.recall, "path_mean_cm": float(d.mean()), "path_max_cm": float(d.max()),
            "path_max_share_of_height": float(d.max() / height), "fv_input": fv_in, "fv_output": fv_out,
            "fv_ratio": fv_out / max(fv_in, 1e-9), "same_joints": out.skeleton.names == inp.skeleton.names,
            "same_channels": out.channels == inp.channels, "same_fps": abs(out.fps - inp.fps) < 1e-9,
            "frames": [out.num_frames, inp.num_frames], "unit": match.unit, "family": match.family}


def main() -> None:
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, m in inputs(Path(tmp)).items():
            reading = f_delta_reading(m)
            for job in ("project", "transfer"):
                t0 = time.perf_counter()
                out = jc.project_motion(m) if job == "project" else jc.transfer_motion(m, STYLE)
                rows[f"{name} / {job}"] = {**judge(m, out), **reading, "seconds": time.perf_counter() - t0}
                r = rows[f"{name} / {job}"]
                print(f"{name:24s} {job:8s} P/R {r['precision']:.2f}/{r['recall']:.2f}  path max {r['path_max_cm']:.1f} cm "
                      f"({100 * r['path_max_share_of_height']:.1f} % of height)  Fv {r['fv_ratio']:.2f}x  {r['unit']}  "
                      f"f_δ(hip) {r['fdelta_precision']:.2f}/{r['fdelta_recall']:.2f}  "
                      f"retargeted labels {r['retargeted_labels_precision']:.2f}/{r['retargeted_labels_recall']:.2f}")
        # a style on a third skeleton: Xia's "sexy" walk (CMU) onto the 100STYLE walk
        content, style = jc.load_bvh(MOCAP / "100style-excerpt" / "Neutral_FW.bvh"), jc.load_bvh(XIA_STYLE)
        t0 = time.perf_counter()
        out = jc.transfer_motion(content, style)
        rows["100style forward walk / transfer, Xia sexy walk as style"] = {**judge(content, out), **f_delta_reading(content),
                                                                          "seconds": time.perf_counter() - t0}
        r = rows["100style forward walk / transfer, Xia sexy walk as style"]
        print(f"100style walk, Xia style: P/R {r['precision']:.2f}/{r['recall']:.2f}  path max {r['path_max_cm']:.1f} cm  "
              f"Fv {r['fv_ratio']:.2f}x")
    write_json(RESULTS / "skeletons" / "result.json",
               {"about": __doc__.strip().splitlines()[0], "style": STYLE.name, "rows": rows})


if __name__ == "__main__":
    main()
