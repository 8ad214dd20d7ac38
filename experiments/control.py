"""Control through the hip on held-out Bandai walks (main paper §4, Table 5).

Three stages, each writing ``experiments/results/control/<stage>/result.json``:

    python experiments/control.py sweep     # choose λ, σ for Eq. 6 on the validation walks
    python experiments/control.py edit      # switch legs / add one step on the test walks, chosen λ, σ (and the paper's
                                            # per-frame problem on the first 8)
    python experiments/control.py table5    # hip scaling 0.5 / 1.5, hip replacing, projection of raw clips and of samples
    python experiments/control.py duty      # stance share against walking speed in the data and under hip scaling, and
                                            # the scaled walks' contact P/R under the three readings of the contact rule
    python experiments/control.py keep-timing --clips 8   # hip scaling followed by Eq. 6 towards the unscaled
                                            # timing, on validation walks: does f_δ's agreement carry to the labels?

"Walks" are the straight walks (content ``walk``) of Bandai-Namco 1 and 2, whole clips at 30 fps; validation
takes are the bundled manifold's own (held out of its training), test takes the dataset's held-out split. Every
number is read off the reconstructed animation (velocity mode at the manifold's drift gain), as the paper does.
"""

import argparse
import json
import time

import jax
import numpy as np
from common import RESULTS, bandai_folders, record_run, run_dir, write_json

import jaxcontact as jc
from jaxcontact import control
from jaxcontact import datasets as D
from jaxcontact.manifold import decoded_motion, project_clip
from jaxcontact.metrics import contact_precision_recall, trajectory_error
from jaxcontact.representation.clip import encode_motion

# the sweep's grid: this project's problem (smooth changes from the shifted start) and the paper's (per frame, from h)
GRID = [{"smoothing": 3.0, "start": "shift", "lam": lam, "sigma": sigma} for lam in (1e-3, 1e-2) for sigma in (1.0, 10.0)]
# the paper's problem (ĥ per frame from h) at the best of the first look's four (λ, σ) on a bundled walk; it runs
# to its step limit (100 steps here: a solve of a 7 s clip at 256 steps takes about 30 s), so it is scored on the
# test walks only, not swept
PAPER = {"smoothing": 0.0, "start": "input", "lam": 0.1, "sigma": 0.01, "max_steps": 100}
EDITS = ("switch-legs", "add-steps")
RULE = ("max over settings where every solve converged of min(label precision, label recall) over both edits, "
        "path within 10 cm; ties to the larger σ")


def split_dataset():
    """The Bandai-Namco clips with the bundled manifold's validation takes held out."""
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig())
    val = jc.load_manifold().info["validation"]
    return ds.with_validation(val["fraction"], val["seed"])


def walks(split):
    ds = split_dataset()
    return [ds.sources[i] for i in ds.clip_ids(split) if ds.sources[i].content == "walk"]


def load(src, profile):
    return encode_motion(jc.load_bvh(src.path), profile, source=src.path)


def written(clip, m, feats, hip):
    """The animation D(z, ĥ) reconstructs to, re-encoded (its contact labels, root path)."""
    return encode_motion(decoded_motion(m, clip, feats, hip), clip.profile)


def target_of(clip, edit):
    base = clip.contacts.astype(np.float32)
    return control.switch_legs(base) if edit == "switch-legs" else control.add_steps(base, 1)


def edit_rows(clips, settings, m, f):
    """Per setting and edit: pooled label / f_δ precision-recall against the pattern, mean path error, solves."""
    acc = {(i, e): {"label": None, "fdelta": None, "xz": [], "results": [], "steps": [], "seconds": [], "agreement": []}
           for i in range(len(settings)) for e in EDITS}
    for n, clip in enumerate(clips):
        for e in EDITS:
            tgt = target_of(clip, e)
            for i, s in enumerate(settings):
                t = time.perf_counter()
                feats, h_hat, pred, rep = control.edit_contacts(m, f, clip.features, clip.hip, tgt, s["lam"], s["sigma"],
                                                                smoothing=s["smoothing"], start=s["start"],
                                                                max_steps=s.get("max_steps", 1024))
                jax.block_until_ready(feats)
                a = acc[i, e]
                a["seconds"].append(time.perf_counter() - t)
                w = written(clip, m, feats, h_hat)
                lab = contact_precision_recall([w.contacts], [tgt.astype(bool)])
                fd = contact_precision_recall([np.asarray(pred)], [tgt.astype(bool)])
                a["label"] = lab if a["label"] is None else a["label"] + lab
                a["fdelta"] = fd if a["fdelta"] is None else a["fdelta"] + fd
                a["xz"].append(trajectory_error(w.encoded.root_pos, w.encoded.root_yaw, clip.encoded.root_pos,
                                                clip.encoded.root_yaw)[0])
                a["results"].append(control.RESULT_NAMES[int(rep.result)] if bool(rep.reached) or int(rep.result)
                                    else "pattern not reached")
                a["steps"].append(int(rep.steps))
                a["agreement"].append(float(rep.agreement))
        print(f"clip {n + 1}/{len(clips)} done", flush=True)
    rows = []
    for i, s in enumerate(settings):
        row = dict(s)
        for e in EDITS:
            a = acc[i, e]
            row[e] = {"label_precision": a["label"].precision, "label_recall": a["label"].recall,
                      "target_precision": a["fdelta"].precision, "target_recall": a["fdelta"].recall,
                      "xz_cm": float(np.mean(a["xz"])), "converged": sum(r == "successful" for r in a["results"]),
                      "solves": len(a["results"]), "not_converged": sorted({r for r in a["results"] if r != "successful"}),
                      "min_agreement": float(np.min(a["agreement"])), "median_steps": float(np.median(a["steps"])), "median_seconds": float(np.median(a["seconds"])),
                      "events": a["label"].reference}
        rows.append(row)
    return rows


def _score(row):
    ok = all(row[e]["converged"] == row[e]["solves"] and row[e]["xz_cm"] <= 10 for e in EDITS)
    return (ok, min(min(row[e]["label_precision"], row[e]["label_recall"]) for e in EDITS), row["sigma"])


def sweep(args):
    m, f = jc.load_manifold(), jc.load_fdelta()
    srcs = walks("val")[: args.clips]
    clips = [load(s, m.profile) for s in srcs]
    rows = edit_rows(clips, GRID, m, f)
    if args.clips is not None:  # a smoke run: nothing recorded
        print(json.dumps(rows, indent=1))
        return
    best = max(rows, key=_score)
    out = run_dir("control", "sweep")
    cmd = "python experiments/control.py sweep"
    write_json(out / "result.json", {"command": cmd, "split": "val", "clips": names,
                                     "rule": RULE, "rows": rows, "chosen": best})
    record_run("control", "sweep", status="study", command=cmd,
               recipe="Eq. 6 λ, σ chosen on the validation walks for switch-legs and add-one-step edits",
               chosen={"lam": best["lam"], "sigma": best["sigma"], "smoothing": best["smoothing"], "start": best["start"]})
    print(json.dumps(best, indent=1))


def edit(args):
    m, f = jc.load_manifold(), jc.load_fdelta()
    chosen = json.loads((RESULTS / "control" / "sweep" / "result.json").read_text())
    settings = [{k: chosen["chosen"][k] for k in ("smoothing", "start", "lam", "sigma")}, PAPER]
    srcs = walks("test")
    clips = [load(s, m.profile) for s in srcs]
    rows = edit_rows(clips, settings[:1], m, f)
    # the paper's per-frame problem costs a dense solve over 3·F unknowns per step: on the first few walks only
    paper = edit_rows(clips[: args.paper_clips], settings[1:], m, f)[0]
    paper["clips"] = args.paper_clips
    rows.append(paper)
    out = run_dir("control", "edit")
    cmd = "python experiments/control.py edit"
    write_json(out / "result.json", {"command": cmd, "split": "test", "clips": names,
                                     "settings_from": "experiments/results/control/sweep/result.json", "rows": rows})
    r = rows[0]
    record_run("control", "edit", status="study", command=cmd,
               recipe="Eq. 6 contact edits of the test walks with λ, σ chosen on validation, and the paper's per-frame problem",
               headline={e: {k: round(r[e][k], 3) for k in ("label_precision", "label_recall", "xz_cm")} for e in EDITS})
    print(json.dumps(rows, indent=1))


def _path_length(root_pos):
    """Ground distance travelled (cm) along a root path ``(F, 3)``."""
    return float(np.sum(np.linalg.norm(np.diff(np.asarray(root_pos)[:, [0, 2]], axis=0), axis=-1)))


TABLE5_RULES = {"own": "table5", "paper": "table5-paper-rules"}  # --rules: the run folder


def table5(args):
    """The rows of the paper's Table 5 that need no generator, on the test walks
    (:func:`jaxcontact.evaluation.capability.evaluate_capability`), by the manifold's own rules or the paper's."""
    from jaxcontact.evaluation.capability import capability_clips, evaluate_capability

    m = jc.load_manifold()
    ds = split_dataset()
    clips = capability_clips(ds, m.profile, "test")  # the clips reproduce re-runs the rows on
    names = [ds.sources[i].path.split("/")[-1] for i in ds.clip_ids("test") if ds.sources[i].content == "walk"]
    rules = jc.InferenceRules.paper() if args.rules == "paper" else None
    res = evaluate_capability(m, clips, rules=rules, progress=lambda row: print(row, flush=True))
    run = TABLE5_RULES[args.rules]
    out = run_dir("control", run)
    cmd = "python experiments/control.py table5" + (" --rules paper" if args.rules == "paper" else "")
    paper = {"Hip scaling": {"xz_cm": 0.62, "angle_rad": 0.0065, "contact_precision": 0.760, "contact_recall": 0.763, "foot_skating": 0.86},
             "Hip replacing": {"xz_cm": 0.44, "angle_rad": 0.0044, "contact_precision": 0.927, "contact_recall": 0.908, "foot_skating": 0.57},
             "Project MP+dec": {"xz_cm": 1.2, "angle_rad": 0.009, "contact_precision": 0.794, "contact_recall": 0.839, "foot_skating": 0.53}}
    write_json(out / "result.json", {"command": cmd, "split": "test", "clips": names,
                                     **res, "paper_table5": paper,
                                     "note": "the paper applies these to its style-transfer outputs on its own data; here to raw test walks"})
    record_run("control", run, status="study", command=cmd,
               recipe="Table 5 rows without a generator on the test walks (speed 0.5/1.5, hip replacing, projection)"
                      + (", by the paper's inference rules" if args.rules == "paper" else ""))


READINGS = {"project (1 cm², 5 cm above rest)": (1.0, 5.0),
            "paper, cm (0.02 cm², 10 cm)": (0.02, 10.0),
            "paper, m (0.02 m² = 200 cm², 10 cm)": (200.0, 10.0)}


def duty(args):
    """Does the manifold change the stance share with speed as the data does? (1) Over the training walks,
    the stance share (the project's labels) against the mean ground speed; (2) on the test walks, the
    projection and the ×0.5 / ×1.5 hip-scaled outputs, where their speed and stance share sit against (1);
    (3) the scaled outputs' contact P/R against the unscaled projection under each reading of supplement
    Eq. 2 (labels recomputed on the same animations)."""
    m = jc.load_manifold()
    speed = lambda c: _path_length(c.encoded.root_pos) / (c.num_frames - 1) * 30.0  # noqa: E731
    data = [(speed(c), float(c.contacts.mean())) for c in (load(s, m.profile) for s in walks("train"))]
    v, st = np.array(data).T
    slope, icpt = np.polyfit(v, st, 1)
    bins = np.quantile(v, [0, 0.25, 0.5, 0.75, 1.0])
    binned = [{"speed_cm_s": [float(a), float(b)], "clips": int(np.sum((v >= a) & (v <= b))),
               "stance_share": float(st[(v >= a) & (v <= b)].mean())} for a, b in zip(bins[:-1], bins[1:])]
    rows = {"data (training walks)": {"clips": len(v), "pearson_r": float(np.corrcoef(v, st)[0, 1]),
                                      "fit": {"stance_per_100_cm_s": float(slope * 100), "intercept": float(icpt)},
                                      "quartiles": binned}}
    clips = [load(s, m.profile) for s in walks("test")]
    motions = {1.0: [decoded_motion(m, c, project_clip(m, c.features, c.hip), c.hip)
                     for c in clips]}
    for s in (0.5, 1.5):
        motions[s] = []
        for c in clips:
            h = np.asarray(control.scale_speed(c.hip, s))
            motions[s].append(decoded_motion(m, c, control.decode_along_jit(m, c.features, c.hip, h), h))
    label = lambda mo, ev, eh: encode_motion(mo, m.profile, eps_v=ev, eps_h=eh).contacts  # noqa: E731
    unscaled = {name: [label(mo, ev, eh) for mo in motions[1.0]] for name, (ev, eh) in READINGS.items()}
    for s, ms in motions.items():
        ws = [encode_motion(mo, m.profile) for mo in ms]
        vs = np.array([speed(w) for w in ws])
        sh = np.array([w.contacts.mean() for w in ws])
        r = {"speed_cm_s": float(vs.mean()), "stance_share": float(sh.mean()),
             "stance_share_the_data_fit_gives": float(np.mean(icpt + slope * vs))}
        if s != 1.0:
            for name, (ev, eh) in READINGS.items():
                ref, got = unscaled[name], [label(mo, ev, eh) for mo in ms]
                c = contact_precision_recall(got, ref)
                r[name] = {"contact_precision": c.precision, "contact_recall": c.recall,
                           "stance_share": float(np.mean([g.mean() for g in got])),
                           "stance_share_unscaled": float(np.mean([q.mean() for q in ref]))}
        rows["projection" if s == 1.0 else f"hip scaling {s:g}"] = r
        print(s, r, flush=True)
    out = run_dir("control", "duty")
    cmd = "python experiments/control.py duty"
    write_json(out / "result.json", {"command": cmd, "rows": rows, "readings": {k: {"eps_v_cm2": a, "eps_h_cm": b}
                                                                                 for k, (a, b) in READINGS.items()}})
    record_run("control", "duty", status="study", command=cmd,
               recipe="stance share against speed in the training walks, under hip scaling on the test walks, and the "
                      "scaled walks' contact P/R under three readings of the contact rule")


def keep_timing(args):
    """Scale the hip by 0.5 / 1.5, then solve Eq. 6 (``edit_hip``) from the scaled hip towards the unscaled
    projection's contact labels, decode and label the written animation: contact P/R against the unscaled
    projection, the distance ratio, convergence and the stance share, at the chosen (λ, σ) and σ = 10, on the
    first ``--clips`` validation walks (a probe, not a test-walk result)."""
    m, fd = jc.load_manifold(), jc.load_fdelta()
    clips = [load(s, m.profile) for s in walks("val")[: args.clips or None]]
    proj = [written(c, m, project_clip(m, c.features, c.hip), c.hip) for c in clips]
    chosen = json.loads((RESULTS / "control" / "sweep" / "result.json").read_text())["chosen"]
    rows = []
    for s in (0.5, 1.5):
        plain = []  # plain scaling, the reference the solves are compared with
        for c in clips:
            hs = np.asarray(control.scale_speed(c.hip, s))
            plain.append(written(c, m, control.decode_along_jit(m, c.features, c.hip, hs), hs))
        cq = contact_precision_recall([o.contacts for o in plain], [p.contacts for p in proj])
        for lam, sigma in ((chosen["lam"], chosen["sigma"]), (chosen["lam"], 10.0)):
            outs, ratio, conv = [], [], 0
            for c, p in zip(clips, proj):
                hs = np.asarray(control.scale_speed(c.hip, s))
                hh, rep = control.edit_hip(fd, hs, p.contacts.astype(np.float32), lam, sigma)
                hh = np.asarray(hh)
                w = written(c, m, control.decode_along_jit(m, c.features, c.hip, hh), hh)
                outs.append(w)
                ratio.append(_path_length(w.encoded.root_pos) / _path_length(p.encoded.root_pos))
                conv += bool(rep.converged)
            cp = contact_precision_recall([o.contacts for o in outs], [p.contacts for p in proj])
            rows.append({"scale": s, "lam": lam, "sigma": sigma, "contact_precision": cp.precision,
                         "contact_recall": cp.recall, "plain_scaling_precision": cq.precision,
                         "plain_scaling_recall": cq.recall, "distance_ratio": float(np.mean(ratio)),
                         "converged": conv, "clips": len(clips),
                         "stance_share": float(np.mean([o.contacts.mean() for o in outs])),
                         "stance_share_unscaled": float(np.mean([p.contacts.mean() for p in proj]))})
            print(rows[-1], flush=True)
    cmd = f"python experiments/control.py keep-timing --clips {args.clips}"
    write_json(run_dir("control", "keep-timing") / "result.json", {"command": cmd, "split": "val", "rows": rows})
    record_run("control", "keep-timing", status="study", command=cmd,
               recipe="hip scaling then Eq. 6 towards the unscaled timing, on validation walks")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("stage", choices=["sweep", "edit", "table5", "duty", "keep-timing"])
    ap.add_argument("--clips", type=int, help="sweep: only the first N validation walks, printed, not recorded; keep-timing: the first N")
    ap.add_argument("--paper-clips", type=int, default=8, help="edit: test walks the paper's per-frame problem is scored on")
    ap.add_argument("--rules", choices=tuple(TABLE5_RULES), default="own",
                    help="table5: the manifold's own inference rules (control/table5) or the paper's (control/table5-paper-rules)")
    a = ap.parse_args()
    {"sweep": sweep, "edit": edit, "table5": table5, "duty": duty, "keep-timing": keep_timing}[a.stage](a)
