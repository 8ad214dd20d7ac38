"""Why a removed step is not realised on some walks (issue "Contacts that happen"): the written foot across
the removed swing, and three changes that do not realise it.

    python experiments/remove_step_study.py     # the 8 validation walks of experiments/edit_events.py

For each walk, ``jaxcontact.edit_motion`` with one step removed and the feet objective with its squared stance
term (the library's defaults before 2026-12-24, as ``edit_events.py --split val --clips 8 --edit remove-steps-1
--feet-stop --feet-stance squared``; the default since, ``"log"``, realises all 8: ``val-remove-steps-1-feet-stance-log-feet-stop``). Where the edit is not
realised: the written foot of the removed swing, frame by frame over it (ankle and toe height above the floor,
their squared displacement to the next frame against the contact rule's ε_v, and the root's ground speed
against the input's), and the same edit with (a) the walk stopped entirely across the pause (``keep=0`` in
:func:`jaxcontact.control.paused_hip`; 0.1 in the library), (b) the feet objective weighted over 25 frames
either side of each event (:func:`jaxcontact.control.feet.edit_weight`; 15 in the library), (c) the written
animation's feet locked by IK on the pattern where it differs from the input (the foot lock of
``transfer --lock-feet``, leash 5, 15 and 30 cm). The variants swap those two library functions for the run.
Writes ``experiments/results/control/remove-step-study/result.json``.
"""

import functools

import numpy as np
from common import record_run, run_dir, write_json
from control import walks

import jaxcontact as jc
from jaxcontact import control
from jaxcontact.control import feet as ft
from jaxcontact.metrics import clip_foot_skating
from jaxcontact.pipeline import edit_motion, judge_events
from jaxcontact.representation.clip import encode_motion
from jaxcontact.representation.contacts import EPS_H, EPS_V
from jaxcontact.representation.footlock import lock_motion

REMOVE = functools.partial(control.remove_steps, n=1)
PAUSE, WEIGHT = control.paused_hip, ft.edit_weight


def edit(motion, pause=PAUSE, weight=WEIGHT):
    control.paused_hip, ft.edit_weight = pause, weight
    try:
        return edit_motion(motion, REMOVE, objective="feet", feet_stance="squared", baselines=False)
    finally:
        control.paused_hip, ft.edit_weight = PAUSE, WEIGHT


def trace(out, base, rep) -> dict:
    """The removed swing's foot in the written animation, frame by frame from 6 before its lift-off to 6 after
    its touch-down."""
    enc = encode_motion(out, base.profile)
    leg = 0 if rep.events[0].leg == "left" else 1
    ankle, toe = list(enc.joint_index().feet)[2 * leg: 2 * leg + 2]
    p, floor = np.asarray(enc.positions), float(enc.encoded.floor)
    root, root0 = np.asarray(enc.encoded.root_pos)[:, [0, 2]], np.asarray(base.encoded.root_pos)[:, [0, 2]]
    frames = range(rep.events[0].frame - 6, min(rep.events[-1].frame + 7, len(p) - 1))
    d2 = lambda j, f: float(np.sum((p[f + 1, j] - p[f, j]) ** 2))  # noqa: E731
    rows = [{"frame": f, "target": int(rep.target[f, leg]), "written": int(rep.labels[f, leg]),
             "ankle_height_cm": float(p[f, ankle, 1] - floor), "toe_height_cm": float(p[f, toe, 1] - floor),
             "ankle_sq_step_cm2": d2(ankle, f), "toe_sq_step_cm2": d2(toe, f),
             "root_speed_cm": float(np.linalg.norm(root[f + 1] - root[f])),
             "input_root_speed_cm": float(np.linalg.norm(root0[f + 1] - root0[f]))} for f in frames]
    sliding = [r for r in rows if r["target"] and not r["written"]]
    return {"leg": rep.events[0].leg, "frames": rows, "eps_v_cm2": EPS_V, "eps_h_cm": EPS_H,
            "stance_frames_written_off": len(sliding),
            "their_toe_height_max_cm": max((r["toe_height_cm"] for r in sliding), default=None),
            "their_toe_step_max_cm": max((r["toe_sq_step_cm2"] ** 0.5 for r in sliding), default=None),
            "their_root_speed_max_cm": max((r["root_speed_cm"] for r in sliding), default=None)}


def locked(out, base, rep, leash_cm) -> dict:
    enc = encode_motion(out, base.profile)
    c = np.asarray(enc.contacts, np.float32).copy()
    t = np.asarray(rep.target, np.float32)
    changed = t != np.asarray(base.contacts, np.float32)
    c[changed] = t[changed]
    lk = encode_motion(lock_motion(out, enc.profile.foot_indices(out.skeleton), c, radius=leash_cm / enc.profile.scale),
                       base.profile)
    ev = judge_events(base.contacts, rep.target, lk.contacts)
    return {"realised": all(e.realised for e in ev), "fv_ratio": clip_foot_skating(lk) / clip_foot_skating(base)}


def main():
    srcs = walks("val")[:8]
    rows = []
    for s in srcs:
        m = jc.load_bvh(s.path)
        base = encode_motion(m, jc.load_manifold().profile)
        out, rep = edit(m)
        row = {"clip": s.path.split("/")[-1], "realised": rep.realised,
               "missed": [{"leg": e.leg, "kind": e.kind, "frame": e.frame} for e in rep.missed()]}
        if not rep.realised:
            row["trace"] = trace(out, base, rep)
            row["full_stop"] = edit(m, pause=functools.partial(PAUSE, keep=0.0))[1].realised
            row["weight_radius_25"] = edit(m, weight=functools.partial(WEIGHT, radius=25))[1].realised
            row["ik_lock_on_the_pattern"] = {f"{r:g} cm": locked(out, base, rep, r) for r in (5.0, 15.0, 30.0)}
        rows.append(row)
        t = row.get("trace", {})
        print(row["clip"], "realised" if rep.realised else
              f"not realised: {t['stance_frames_written_off']} stance frames written off, toe up to "
              f"{t['their_toe_height_max_cm']:.1f} cm, stepping {t['their_toe_step_max_cm']:.1f} cm a frame, root "
              f"{t['their_root_speed_max_cm']:.2f} cm a frame; full stop {row['full_stop']}, radius 25 "
              f"{row['weight_radius_25']}, IK lock {[v['realised'] for v in row['ik_lock_on_the_pattern'].values()]}",
              flush=True)
    failed = [r for r in rows if not r["realised"]]
    cmd = "python experiments/remove_step_study.py"
    write_json(run_dir("control", "remove-step-study") / "result.json", {
        "command": cmd, "split": "val", "clips": len(rows), "realised": len(rows) - len(failed), "rows": rows,
        "any_variant_realised": any(r["full_stop"] or r["weight_radius_25"] or
                                    any(v["realised"] for v in r["ik_lock_on_the_pattern"].values()) for r in failed)})
    record_run("control", "remove-step-study", status="study", command=cmd,
               recipe="a removed step's written foot on the validation walks, and three changes that were tried")


if __name__ == "__main__":
    main()
