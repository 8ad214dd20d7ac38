"""What a manifold lets through: its own projection of real takes (issue "Style you can see", items 3-5).

    python experiments/manifold_ceiling.py [--manifold PATH] [--split val] [--run NAME]

A generator can only write what the frozen decoder D(z, H) can: this measures that ceiling on a split's takes,
for the bundled manifold or any other (``--manifold``: a training workdir or an exported ``.msgpack``), reconstructed
at the drift gain the bundled generator's outputs are (0.1; ``--drift-gain``), as the root's heading moves the
root-frame figures.

* *Actions*: every Bandai-Namco dataset-1 take of the split whose action is not locomotion (bow, bye, byebye,
  call, the dances, guide, kick, punch, respond, slash), projected through the manifold along its own hip and
  read back from the written animation: the share of its most-moving end-effector's reach it keeps
  (``jaxcontact.evaluation.style.reach``) and the worst end-effector's mean distance from the take's, frame by
  frame relative to the hips; the bars of ``experiments/action_content.py`` (75-125 %, 12 cm).
* *Styles*: every dataset-2 walk of the split of each style but normal, projected the same way, and its shift
  towards its style from each normal walk of the split (``visible_style.py``'s "projection of the style take"
  row: 1 is as styled as the real take's own distance from normal, about 1 on real takes).

Writes ``experiments/results/manifold/<run>/ceiling-<split>.json`` (``--run`` defaults to ``sequence-cpu``, the bundled manifold's run).
"""

import argparse
import time

import numpy as np
from common import bandai_folders, record_run, run_dir, write_json
from visible_style import sources

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact.core.checks import json_safe
from jaxcontact.evaluation import style as vs
from jaxcontact.manifold import load as load_manifold, project_clip
from jaxcontact.manifold.clips import decoded_motion
from jaxcontact.representation.clip import encode_motion

EFFECTORS = ("Head", "Hand_L", "Hand_R", "Toes_L", "Toes_R")
BARS = {"reach_share": (0.75, 1.25), "effector_distance_cm": 12.0}
LOCOMOTION = ("walk", "walk-back", "walk-left", "walk-right", "run", "dash")


def projected(m, clip):
    """``clip`` through the manifold along its own hip, as the written animation's encoding."""
    return encode_motion(decoded_motion(m, clip, project_clip(m, clip.features, clip.hip), clip.hip), m.profile)


def action_row(m, clip, eff):
    reaches = [vs.reach(clip.features, j) for j in eff]
    most = int(np.argmax(reaches))
    w = projected(m, clip)
    d = vs.joint_distances(w.features, clip.features, eff)
    share = vs.reach(w.features, eff[most]) / max(reaches[most], 1e-9)
    return {"most_moving": EFFECTORS[most], "reach_cm": reaches[most], "reach_share": share,
            "effector_distance_cm": dict(zip(EFFECTORS, d.tolist())), "effector_distance_max_cm": float(d.max()),
            "meets_bars": bool(BARS["reach_share"][0] <= share <= BARS["reach_share"][1]
                               and d.max() <= BARS["effector_distance_cm"])}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifold", help="a manifold workdir or .msgpack (default: the bundled one)")
    ap.add_argument("--drift-gain", type=float, help="reconstruct at this drift gain (default: the bundled generator's, "
                    "which its outputs are reconstructed at)")
    ap.add_argument("--split", choices=("train", "val", "test"), default="val")
    ap.add_argument("--run", default="sequence-cpu", help="result folder under experiments/results/manifold/ (default: the bundled manifold's run)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    bundled = jc.load_transfer().manifold
    m = bundled if args.manifold is None else load_manifold(args.manifold)
    m = m.with_rules(m.rules.replace(drift_gain=bundled.rules.drift_gain if args.drift_gain is None else args.drift_gain))
    enc = lambda path: encode_motion(jc.load_bvh(path), m.profile, source=str(path))  # noqa: E731

    ds = D.build_dataset(bandai_folders(), D.DatasetConfig())
    val = bundled.info["validation"]  # every manifold here holds out the bundled one's validation takes
    ds = ds.with_validation(val["fraction"], val["seed"])
    takes = [ds.sources[i] for i in ds.clip_ids(args.split)]
    actions = sorted((s for s in takes if s.take.startswith("dataset-1") and s.content not in LOCOMOTION),
                     key=lambda s: s.path)
    names = m.skeleton.names
    eff = [names.index(n) for n in EFFECTORS]
    action_rows = []
    for s in actions:
        row = {"take": s.path.split("/")[-1], "action": s.content, "style": s.style, **action_row(m, enc(s.path), eff)}
        action_rows.append(row)
        print(f"{row['take']:<40} {row['most_moving']:<7} reach {row['reach_cm']:5.1f} cm  kept {row['reach_share']:.2f}  "
              f"worst end-effector {row['effector_distance_max_cm']:.1f} cm", flush=True)

    fit = {}
    for s in sources("fit", bundled):
        fit.setdefault(s.style, []).append(vs.descriptor(enc(s.path).features))
    axes = vs.fit_axes(fit)
    held = {}
    for s in sources(args.split, bundled):
        held.setdefault(s.style, []).append(s)
    normals = [vs.descriptor(enc(n.path).features) for n in held.get("normal", [])]
    styles = {}
    for label in axes.labels:
        if label == axes.reference or label not in held or not normals:
            continue
        real, proj = [], []
        for s in held[label]:
            clip = enc(s.path)
            dr, dp = vs.descriptor(clip.features), vs.descriptor(projected(m, clip).features)
            real += [vs.shift(axes, label, dr, n) for n in normals]
            proj += [vs.shift(axes, label, dp, n) for n in normals]
        styles[label] = {"takes": len(held[label]), "real_take_shift": float(np.mean(real)),
                         "projection_shift": float(np.mean(proj))}
        print(f"{label:<10} {len(held[label])} takes: real {styles[label]['real_take_shift']:.2f}, projected "
              f"{styles[label]['projection_shift']:.2f}", flush=True)

    summary = {
        "actions": len(action_rows), "actions_meeting_both_bars": sum(r["meets_bars"] for r in action_rows),
        "reach_share_median": float(np.median([r["reach_share"] for r in action_rows])) if action_rows else None,
        "effector_distance_max_cm_median": (float(np.median([r["effector_distance_max_cm"] for r in action_rows]))
                                            if action_rows else None),
        "projection_shift_mean_over_styles": float(np.mean([v["projection_shift"] for v in styles.values()]))
        if styles else None}
    print(summary, flush=True)
    command = "python experiments/manifold_ceiling.py" + (f" --manifold {args.manifold}" if args.manifold else "") + (
        f" --drift-gain {args.drift_gain:g}" if args.drift_gain is not None else "") + f" --split {args.split} --run {args.run}"
    res = {"command": command, "manifold": args.manifold or "bundled", "drift_gain": m.rules.drift_gain,
           "split": args.split, "bars": BARS,
           "summary": summary, "actions": action_rows, "styles": styles, "seconds": round(time.perf_counter() - t0, 1)}
    out = run_dir("manifold", args.run)
    write_json(out / f"ceiling-{args.split}.json", json_safe(res))
    record_run("manifold", args.run, **{f"ceiling_{args.split}": summary})


if __name__ == "__main__":
    main()
