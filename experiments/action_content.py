"""Non-walking content with a walking style (issue "Style you can see", item 5).

    python experiments/action_content.py [--run NAME]

Each Bandai-Namco dataset-1 action of the normal style (kick, two punches, two slashes, the short dance, the
bow) is the content, each elderly walk of the dataset-2 test takes the style motion; whole clips through
``jaxcontact.transfer_motion`` at style dial 1, read back from the written animation. For each output: the
end-effector (head, hands, toes) that moves most in the content (``jaxcontact.evaluation.style.reach``: its
largest distance from its median root-frame position) and the share of that reach the output keeps (bar 75-125
%); each end-effector's mean distance from the content's, frame by frame relative to the hips
(``joint_distances``; bar 12 cm for all five); and the shift towards elderly in posture and gait, by the
directions fitted on walks (``visible_style.py``; indicative only, a kick is not a walk), and the elderly
posture of the spine alone (the mean root-frame pose of the hips, spine, neck and head along the fitted
elderly-minus-normal change of it; 1 as far as a real elderly take's from a normal one's). Rules: the bundled
generator's own, the paper's, the ``"path"`` trajectory dial the file carried before 2026-12-24, the
``"gait"`` style dial, content detail 1 and the ``"walking"`` style limbs (options), alone and together, and the
visible-style options of ``visible_style.py`` (the gait dial, walking limbs, content detail but the legs'). Writes
``experiments/results/transfer/<run>/result.json`` (default ``action-content``) and a film strip of the kick
(content, style, bundled output, the output with content detail, and with the walking limbs too).
"""

import argparse
import time

import numpy as np
from common import bandai_folders, generator, record_run, run_dir, write_json
from visible_style import sources

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact.core.bodyparts import PART_NAMES, body_graph
from jaxcontact.core.checks import json_safe
from jaxcontact.core.profiles import get_profile
from jaxcontact.evaluation import style as vs
from jaxcontact.pipeline import model_rules
from jaxcontact.representation.clip import encode_motion

ACTIONS = ("kick_normal_001", "punch_normal_001", "punch_normal_002", "slash_normal_001", "slash_normal_002",
           "dance-short_normal_001", "bow_normal_001")
EFFECTORS = ("Head", "Hand_L", "Hand_R", "Toes_L", "Toes_R")
BARS = {"reach_share": (0.75, 1.25), "effector_distance_cm": 12.0}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", default="action-content")
    ap.add_argument("--generator", help="a candidate generator (workdir or .msgpack) in place of the bundled one, run "
                    "by the bundled one's rules (the rows keep their names)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    out_dir = run_dir("transfer", args.run)
    tm = generator(args.generator)
    m = tm.manifold
    enc = lambda motion: encode_motion(motion, m.profile)  # noqa: E731
    own = model_rules(tm)
    rules = {"bundled": own, "paper rules": jc.InferenceRules.paper(), "path dial": own.replace(trajectory_dial="path"),
             "bundled, style gait": own.replace(style_dial="gait"),
             "bundled, content detail": own.replace(content_detail=1.0),
             "bundled, style gait, content detail": own.replace(style_dial="gait", content_detail=1.0),
             "bundled, walking limbs": own.replace(style_limbs="walking"),
             "bundled, walking limbs, content detail": own.replace(style_limbs="walking", content_detail=1.0),
             "bundled, style gait, walking limbs, content detail": own.replace(style_dial="gait", style_limbs="walking",
                                                                               content_detail=1.0),
             # the visible-style options (experiments/visible_style.py): the legs get none of the content's detail
             "bundled, style gait, walking limbs, content detail, legs none": own.replace(
                 style_dial="gait", style_limbs="walking", content_detail=1.0, detail_legs="none")}
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig())
    val = m.info["validation"]
    ds = ds.with_validation(val["fraction"], val["seed"])
    split_of = {ds.sources[i].path.split("/")[-1]: split for split in ("train", "val", "test") for i in ds.clip_ids(split)}
    fit = {}
    for s in sources("fit", m):
        fit.setdefault(s.style, []).append(vs.descriptor(enc(jc.load_bvh(s.path)).features))
    axes = vs.fit_axes(fit)
    # the elderly posture in the spine: the mean root-frame pose of the hips, spine, neck and head along the
    # fitted elderly-minus-normal change of it (1: as far as a real elderly take's mean pose from a normal one's)
    J = m.num_joints
    spine = [j for j, p in enumerate(body_graph(m.skeleton, get_profile(m.profile)).joint_part)
             if p == PART_NAMES.index("spine")]
    u = (axes.means["elderly"] - axes.means[axes.reference])[: 3 * J].reshape(J, 3)[spine]

    def spine_posture(out, content):
        d = (vs.descriptor(out) - vs.descriptor(content))[: 3 * J].reshape(J, 3)[spine]
        return float((d * u).sum() / (u * u).sum())
    styles = sorted((s for s in sources("test", m) if s.style == "elderly"), key=lambda s: s.path)
    folder = bandai_folders()[0] / "data"
    rows = []
    for action in ACTIONS:
        path = folder / f"dataset-1_{action}.bvh.gz"
        if not path.is_file():
            print(f"{path.name}: not in the shared data, skipped", flush=True)
            continue
        cmotion = jc.load_bvh(path)
        cclip = enc(cmotion)
        names = cclip.motion.skeleton.names
        eff = [names.index(n) for n in EFFECTORS]
        reaches = [vs.reach(cclip.features, j) for j in eff]
        most = int(np.argmax(reaches))
        for s in styles:
            smotion = jc.load_bvh(s.path)
            row = {"content": path.name, "content_split": split_of.get(path.name), "style": s.path.split("/")[-1],
                   "most_moving": EFFECTORS[most], "content_reach_cm": reaches[most], "variants": {}}
            for name, r in rules.items():
                w = enc(jc.transfer_motion(cmotion, smotion, model=tm, rules=r))
                d = vs.joint_distances(w.features, cclip.features, eff)
                share = vs.reach(w.features, eff[most]) / max(reaches[most], 1e-9)
                row["variants"][name] = {
                    "reach_share": share, "effector_distance_cm": dict(zip(EFFECTORS, d.tolist())),
                    "effector_distance_max_cm": float(d.max()),
                    "shift_towards_elderly_walk_fitted": vs.shift(axes, "elderly", vs.descriptor(w.features),
                                                                  vs.descriptor(cclip.features)),
                    "elderly_spine_posture": spine_posture(w.features, cclip.features),
                    "meets_bars": bool(BARS["reach_share"][0] <= share <= BARS["reach_share"][1]
                                       and d.max() <= BARS["effector_distance_cm"])}
            rows.append(row)
            print(f"{path.name:<34} {row['style']:<34} {EFFECTORS[most]:<7} reach {reaches[most]:5.1f} cm  " + "  ".join(
                f"{k}: {v['reach_share']:.2f} / {v['effector_distance_max_cm']:.1f} cm" for k, v in row["variants"].items()),
                flush=True)
            if action == "kick_normal_001" and s is styles[0]:
                from jaxcontact.render.animation import figure_of_clip, render_strip

                figs = [figure_of_clip(cclip, name=f"content: {path.name}"),
                        figure_of_clip(enc(smotion), name=f"style: {row['style']}"),
                        figure_of_clip(enc(jc.transfer_motion(cmotion, smotion, model=tm)),
                                       name="output (bundled, style dial 1)"),
                        figure_of_clip(enc(jc.transfer_motion(cmotion, smotion, model=tm,
                                                              rules=rules["bundled, content detail"])),
                                       name="output (bundled with content detail 1, an option; style dial 1)"),
                        figure_of_clip(enc(jc.transfer_motion(cmotion, smotion, model=tm,
                                                              rules=rules["bundled, walking limbs, content detail"])),
                                       name="output (bundled with walking limbs and content detail 1, options; style dial 1)")]
                render_strip(out_dir / "strip_kick.png", figs)
    summary = {name: {"pairs": len(rows), "meeting_both_bars": sum(r["variants"][name]["meets_bars"] for r in rows),
                      "reach_share_range": [min(r["variants"][name]["reach_share"] for r in rows),
                                            max(r["variants"][name]["reach_share"] for r in rows)],
                      "effector_distance_max_cm_range": [min(r["variants"][name]["effector_distance_max_cm"] for r in rows),
                                                         max(r["variants"][name]["effector_distance_max_cm"] for r in rows)]}
               for name in rules}
    for name in rules:
        summary[name]["elderly_spine_posture_mean"] = float(np.mean([r["variants"][name]["elderly_spine_posture"]
                                                                     for r in rows]))
    command = f"python experiments/action_content.py --run {args.run}" + (
        f" --generator {args.generator}" if args.generator else "")
    res = {"command": command, "generator": args.generator or "bundled", "bars": BARS, "effectors": EFFECTORS,
           "summary": summary, "pairs": rows, "seconds": round(time.perf_counter() - t0, 1)}
    write_json(out_dir / "result.json", json_safe(res))
    record_run("transfer", args.run, status="study", recipe="non-walking dataset-1 actions with an elderly walk as the "
               "style: reach of the most-moving end-effector and the limbs' distance from the content's",
               command=command)
    for name, s in summary.items():
        print(f"{name:<22} bars met on {s['meeting_both_bars']}/{s['pairs']}; reach share {s['reach_share_range'][0]:.2f}-"
              f"{s['reach_share_range'][1]:.2f}; worst end-effector distance {s['effector_distance_max_cm_range'][0]:.1f}-"
              f"{s['effector_distance_max_cm_range'][1]:.1f} cm")


if __name__ == "__main__":
    main()
