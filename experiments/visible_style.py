"""Visible style, and where the style is lost (issue "Style you can see", items 1-3, 6, 7).

    python experiments/visible_style.py [--split test] [--contents N] [--takes N] [--run NAME]

(1) The posture-and-gait directions of ``jaxcontact.evaluation.style`` are fitted on the Bandai-Namco
dataset-2 walks of the training and validation takes (every style; normal the reference) and calibrated on
the split's takes: every real take of a style against every normal take (about 1 if the directions hold),
every normal take against another (about 0). (2) Each normal walk of the split is the content, each take of
each other style the style motion; whole clips, written as a user gets them, re-read from the written
animation:

* ``bundled``: ``jaxcontact.transfer_motion(content, style)``, style dial 1, the generator's own rules (since
  2026-12-24 the ``"anchored"`` trajectory dial: the slow part of the output's hip is the content's own);
* ``paper rules``: the same with ``InferenceRules.paper()`` (k = 0, the code dials);
* ``path dial``: the bundled rules with the ``"path"`` trajectory dial the file carried before (the slow part
  of the hip from the generator's own);
* ``bundled, style gait``: the bundled rules with the ``"gait"`` style dial (the style weight moves the hip's
  fast part towards the style motion's, re-timed into the output's own steps: a departure, not the default);
* ``bundled, style gait, content detail, legs slow`` / ``legs none``: the content's detail without the legs' fast
  part (``detail_legs="slow"``) or without the legs' at all (``"none"``), where much of a walking style is;
* ``bundled, feet locked`` and ``bundled, style gait, feet locked``: those rules, the written feet then planted by
  IK on f_δ of the output's hip (``lock_feet=True``, a post-process);
* ``z-swap``: the style take's own latents decoded along the content's hip (no generator);
* ``generator z, content hip``: the bundled output's latents (re-encoded) decoded along the content's hip;
* ``generator z, style hip``: the same latents along the style take's hip;
* ``projection of the style take``: the style take through the manifold along its own hip (the ceiling the
  decoder allows, as a shift from the content).

Each gets the shift towards the style, the classifier's verdict (SA) on the written animation, the
posture distance from the content (mean joint distance of mean poses, cm) beside the real takes' own, the
frame-by-frame joint distance, and, for the outputs that keep the content's path, the root's ground distance
from the content's over the whole clip (mean and at the end). (3) A film strip per style of its first take
onto the first normal content: content, style, bundled output, the style gait output and the output with
the visible-style options (style gait, content detail but the legs', walking limbs), side by side.

Writes ``experiments/results/transfer/<run>/`` (default ``visible-style-<split>``): ``result.json`` and
``strip_<style>.png``.
"""

import argparse
import time

import numpy as np
from common import bandai_folders, clip_skating, generator, record_run, run_dir, write_json

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact.classifier import model as clf_model
from jaxcontact.control.edit import decode_along
from jaxcontact.core.checks import json_safe
from jaxcontact.evaluation import style as vs
from jaxcontact.manifold import project_clip
from jaxcontact.manifold.clips import decoded_motion
from jaxcontact.metrics import contact_precision_recall
from jaxcontact.pipeline import model_rules
from jaxcontact.representation.clip import encode_motion

VARIANTS = ("bundled", "paper rules", "path dial", "bundled, style gait", "bundled, content detail",
            "bundled, style gait, content detail", "bundled, style gait, content detail, walking limbs",
            "bundled, style gait, content detail, legs slow", "bundled, style gait, content detail, legs none",
            "bundled, style gait, content detail, legs none, walking limbs", "bundled, feet locked",
            "bundled, style gait, feet locked", "bundled, style gait, content detail, legs slow, feet locked", "z-swap",
            "generator z, content hip", "generator z, style hip", "projection of the style take")
GAIT_DETAIL = {"style_dial": "gait", "content_detail": 1.0}
# the bundled rules changed (jaxcontact.core.rules): the trajectory dial the bundled file carried until 2026-12-24
# (the slow part of the hip from the generator's own), the style weight moving the gait too, the content's detail
# added back (to the legs all of it, its slow part or none), the limbs kept where the content does not walk
DEPARTURES = {"path dial": {"trajectory_dial": "path"}, "bundled, style gait": {"style_dial": "gait"},
              "bundled, content detail": {"content_detail": 1.0},
              "bundled, style gait, content detail": GAIT_DETAIL,
              "bundled, style gait, content detail, walking limbs": {**GAIT_DETAIL, "style_limbs": "walking"},
              "bundled, style gait, content detail, legs slow": {**GAIT_DETAIL, "detail_legs": "slow"},
              "bundled, style gait, content detail, legs none": {**GAIT_DETAIL, "detail_legs": "none"},
              "bundled, style gait, content detail, legs none, walking limbs": {**GAIT_DETAIL, "detail_legs": "none",
                                                                                 "style_limbs": "walking"}}
# the same rules, the written feet then planted by IK on f_δ of the output's hip (transfer_motion(lock_feet=True),
# jaxcontact transfer --lock-feet: a post-process, a departure)
LOCKED = {"bundled, feet locked": {}, "bundled, style gait, feet locked": {"style_dial": "gait"},
          "bundled, style gait, content detail, legs slow, feet locked": {**GAIT_DETAIL, "detail_legs": "slow"}}
STRIP_OPTIONS = "bundled, style gait, content detail, legs none, walking limbs"


def sources(split, manifold):
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig())
    val = manifold.info["validation"]
    ds = ds.with_validation(val["fraction"], val["seed"])
    ids = ds.clip_ids(split) if split != "fit" else np.concatenate([ds.clip_ids("train"), ds.clip_ids("val")])
    return [ds.sources[i] for i in ids if ds.sources[i].content == "walk" and ds.sources[i].take.startswith("dataset-2")]


def ground_path(clip):
    return np.asarray(clip.encoded.root_pos)[:, [0, 2]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("val", "test"), default="test")
    ap.add_argument("--contents", type=int, help="the first N normal walks of the split as contents (default all)")
    ap.add_argument("--takes", type=int, help="the first N takes of each style (default all)")
    ap.add_argument("--run", help="result folder under experiments/results/transfer/")
    ap.add_argument("--no-strips", action="store_true")
    ap.add_argument("--content-detail", type=float, default=1.0, help="the content detail of the rows that add it "
                    "(default 1)")
    ap.add_argument("--generator", help="a candidate generator (workdir or .msgpack) in place of the bundled one, run "
                    "by the bundled one's rules (the rows keep their names)")
    ap.add_argument("--write-axes", action="store_true", help="also write the fitted directions into the package "
                    "(jaxcontact/data/style_axes.json)")
    args = ap.parse_args()
    run = args.run or f"visible-style-{args.split}"
    out_dir = run_dir("transfer", run)
    t0 = time.perf_counter()
    tm, clf = generator(args.generator), clf_model.load()
    m = tm.manifold
    profile = m.profile
    enc = lambda motion, src=None: encode_motion(motion, profile, source=src)  # noqa: E731

    # (1) directions from training and validation takes
    fit = {}
    for s in sources("fit", m):
        fit.setdefault(s.style, []).append(vs.descriptor(enc(jc.load_bvh(s.path), s.path).features))
    axes = vs.fit_axes(fit)
    print(f"directions from {sum(axes.counts.values())} takes: {axes.counts}", flush=True)
    if args.write_axes:  # the package's copy, which the demo and users read (jaxcontact.evaluation.style.load_axes)
        from common import ROOT

        vs.save_axes(axes, ROOT / "jaxcontact" / "data" / "style_axes.json",
                     note="fitted by python experiments/visible_style.py --write-axes on the Bandai-Namco dataset-2 "
                          "walks of the training and validation takes (CC BY-NC 4.0 data)")

    held = {}
    for s in sources(args.split, m):
        held.setdefault(s.style, []).append(s)
    for k in held:
        held[k].sort(key=lambda s: s.path)
    normals = held["normal"][: args.contents]
    clips = {s.path: enc(jc.load_bvh(s.path), s.path) for v in held.values() for s in v}
    desc = {p: vs.descriptor(c.features) for p, c in clips.items()}

    calib = {}
    for label in axes.labels:
        real = [vs.shift(axes, label, desc[s.path], desc[n.path]) for s in held.get(label, []) for n in held["normal"]]
        nn = [abs(vs.shift(axes, label, desc[a.path], desc[b.path])) for a in held["normal"] for b in held["normal"]
              if a is not b]
        nm = [vs.shift(axes, label, desc[a.path], axes.means[axes.reference]) for a in held["normal"]]
        rm = [vs.shift(axes, label, desc[s.path], axes.means[axes.reference]) for s in held.get(label, [])]
        dist = [vs.posture_distance(clips[s.path].features, clips[n.path].features)
                for s in held.get(label, []) for n in held["normal"]]
        calib[label] = {"real_take_vs_normal": float(np.mean(real)) if real else None,
                        "real_take_vs_normal_range": [float(np.min(real)), float(np.max(real))] if real else None,
                        "normal_vs_normal_abs": float(np.mean(nn)) if nn else None,
                        "real_take_vs_fitted_normal_mean": float(np.mean(rm)) if rm else None,
                        "normal_take_vs_fitted_normal_mean": float(np.mean(nm)) if nm else None, "pairs": len(real),
                        "real_posture_distance_cm": float(np.mean(dist)) if dist else None}
    nn_dist = [vs.posture_distance(clips[a.path].features, clips[b.path].features)
               for a in held["normal"] for b in held["normal"] if a is not b]

    labels = clf.labels
    pairs = []
    paper = jc.InferenceRules.paper()
    own = model_rules(tm)
    contents = {n.path: jc.load_bvh(n.path) for n in normals}
    for label in axes.labels:
        for s in held.get(label, [])[: args.takes]:
            smotion, sclip = jc.load_bvh(s.path), clips[s.path]
            for n in normals:
                cmotion, cclip = contents[n.path], clips[n.path]
                t = time.perf_counter()
                L = min(cclip.num_frames, sclip.num_frames)
                written = {}
                out = jc.transfer_motion(cmotion, smotion, model=tm)
                written["bundled"] = enc(out)
                written["paper rules"] = enc(jc.transfer_motion(cmotion, smotion, model=tm, rules=paper))
                for v, change in {**DEPARTURES, **LOCKED}.items():
                    change = {**change, "content_detail": args.content_detail} if "content_detail" in change else change
                    written[v] = enc(jc.transfer_motion(cmotion, smotion, model=tm, rules=own.replace(**change),
                                                        lock_feet=v in LOCKED))
                cL = enc(cmotion.frames(0, L))
                sL = enc(smotion.frames(0, L))
                zs = decode_along(m, sclip.features[:L], sclip.hip[:L], cclip.hip[:L])
                written["z-swap"] = enc(decoded_motion(m, cL, zs, cclip.hip[:L]))
                b = written["bundled"]
                gz = decode_along(m, b.features, b.hip, cclip.hip)
                written["generator z, content hip"] = enc(decoded_motion(m, cclip, gz, cclip.hip))
                gs = decode_along(m, b.features[:L], b.hip[:L], sclip.hip[:L])
                written["generator z, style hip"] = enc(decoded_motion(m, sL, gs, sclip.hip[:L]))
                pj = project_clip(m, sclip.features, sclip.hip)
                written["projection of the style take"] = enc(decoded_motion(m, sclip, pj, sclip.hip))
                row = {"content": n.path.split("/")[-1], "style": s.path.split("/")[-1], "label": label, "variants": {}}
                for v, w in written.items():
                    content_feats = cclip.features[: w.num_frames]
                    logits = np.asarray(clf_model.clip_logits(clf, w.features))
                    r = {"shift": vs.shift(axes, label, vs.descriptor(w.features), desc[n.path]),
                         "sa": bool(labels[int(np.argmax(logits))] == label),
                         "posture_distance_cm": vs.posture_distance(w.features, cclip.features)}
                    if w.num_frames == cclip.num_frames:
                        r["frame_distance_cm"] = vs.frame_distance(w.features, content_feats)
                    if v not in ("generator z, style hip", "projection of the style take"):  # the content's path
                        cc = contact_precision_recall([w.contacts], [cclip.contacts[: w.num_frames]])
                        r["contact_precision"], r["contact_recall"] = cc.precision, cc.recall
                        r["foot_skating_ratio"] = clip_skating(w) / max(clip_skating(cclip), 1e-9)
                        d = np.linalg.norm(ground_path(w) - ground_path(cclip)[: w.num_frames], axis=-1)
                        r["path_mean_cm"], r["path_end_cm"] = float(d.mean()), float(d[-1])
                        r["content_distance_cm"] = float(np.linalg.norm(np.diff(ground_path(cclip), axis=0), axis=-1).sum())
                    row["variants"][v] = r
                pairs.append(row)
                if n is normals[0]:
                    first = written  # the film strip's outputs
                print(f"{label:<10} {row['style']:<34} onto {row['content']:<30} "
                      + " ".join(f"{v.split(',')[0][:8]} {row['variants'][v]['shift']:+.2f}" for v in VARIANTS)
                      + f"  ({time.perf_counter() - t:.1f} s)", flush=True)
            if not args.no_strips and s is held[label][0]:
                from jaxcontact.render.animation import figure_of_clip, render_strip

                n = normals[0]
                figs = [figure_of_clip(clips[n.path], name=f"content: {n.path.split('/')[-1]}"),
                        figure_of_clip(clips[s.path], name=f"style: {s.path.split('/')[-1]}"),
                        figure_of_clip(first["bundled"], name="output (bundled, style dial 1)"),
                        figure_of_clip(first["bundled, style gait"],
                                       name="output (bundled with the style gait dial, a departure; style dial 1)"),
                        figure_of_clip(first[STRIP_OPTIONS],
                                       name="output (style gait, content detail 1 but the legs', walking limbs: "
                                            "departures; style dial 1)")]
                render_strip(out_dir / f"strip_{label}.png", figs)

    table = {}
    for label in axes.labels:
        rows = [p for p in pairs if p["label"] == label]
        table[label] = {v: {k: float(np.mean([r["variants"][v][k] for r in rows if k in r["variants"][v]]))
                            for k in sorted({k for r in rows for k in r["variants"][v]})} if rows else None
                        for v in VARIANTS}
    overall = {v: {"shift_mean_over_styles": float(np.mean([table[l][v]["shift"] for l in axes.labels if table[l]])),
                   "sa_mean_over_styles": float(np.mean([table[l][v]["sa"] for l in axes.labels if table[l]]))}
               for v in VARIANTS}
    res = {"command": "python experiments/visible_style.py " + " ".join(
               f"--{k.replace('_', '-')}" + ("" if v is True else f" {v}") for k, v in vars(args).items()
               if v not in (None, False)),
           "split": args.split, "generator": args.generator or "bundled", "fit_takes": axes.counts,
           "descriptor": "per joint: mean root-frame position, its standard deviation, mean speed relative to the root frame",
           "calibration": calib, "normal_vs_normal_posture_distance_cm": float(np.mean(nn_dist)) if nn_dist else None,
           "per_style": table, "overall": overall, "pairs": pairs, "seconds": round(time.perf_counter() - t0, 1)}
    write_json(out_dir / "result.json", json_safe(res))
    record_run("transfer", run, status="study", recipe="visible style of the bundled generator, its paper-rules run "
               "and the decoder's variants, whole clips (issue 'Style you can see')", command=res["command"])
    for v in VARIANTS:
        print(f"{v:<32} shift {overall[v]['shift_mean_over_styles']:+.2f}  SA {overall[v]['sa_mean_over_styles']:.2f}  "
              + " ".join(f"{l} {table[l][v]['shift']:+.2f}" for l in axes.labels if table[l]))


if __name__ == "__main__":
    main()
