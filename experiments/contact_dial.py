"""The contact dial at 1 on whole walks (issue "Contacts that happen", item 4).

    python experiments/contact_dial.py [--split test] [--pairs N]

Pairs of the split's dataset-2 walks: each normal walk the content, each walk of another style that is at
least as long the style and contact motion, kept when the two disagree (their footfalls' P/R against each
other both ≤ 0.5). Each is transferred with style 1, contact 1, trajectory 0 (the paper's contact experiment)
by ``jaxcontact.transfer_motion`` and read back from the written animation:

* ``paper rules``: ``InferenceRules.paper()`` (k = 0, the code dials: z_ct interpolated, the paper's route);
* ``bundled``: the generator's own rules (the ``"timing"`` contact dial, a departure);
* ``bundled, feet realised``: the same with ``realise_contacts=True`` (the written feet solved for the contact
  motion's footfalls, a departure), its feet solve's heights measured from the decoded feet's own rest heights
  (``REALISE_FEET_FLOOR`` ``"own"``, the library's until 2026-12-25), which the solve can lower;
* ``bundled, feet realised, floor kept``: the same with the feet solve's heights measured from the rest heights
  of the output as the dial writes it, fixed, a foot below them penalised (``jaxcontact.pipeline.REALISE_FEET_FLOOR``
  ``"kept"``, the library's since 2026-12-25), so that the solve cannot push a foot through the floor.

For each: the written labels' P/R against the contact motion's and against the content's (one-frame
tolerance), the same against the contact motion's with the written feet's heights measured from the content's
rest heights (``contacts_from_rest``: a foot cannot read as lifted by pushing another frame's foot through the
floor) and how far the written feet's rest heights sink below the content's (cm), the root's ground distance from the content's (mean and largest), the classifier's verdict on the
style motion's label (SA) and Fv against the content's. Writes
``experiments/results/control/contact-dial-<split>/result.json``.
"""

import argparse
import contextlib
import time

import numpy as np
from common import clip_skating, record_run, run_dir, write_json
from visible_style import ground_path, sources

import jaxcontact as jc
from jaxcontact.classifier import model as clf_model
from jaxcontact.core.checks import json_safe
from jaxcontact.metrics import contact_precision_recall
from jaxcontact.representation.clip import encode_motion
from jaxcontact.representation.contacts import contacts_from_rest, foot_rest_heights

WEIGHTS = {"style": 1.0, "contact": 1.0, "trajectory": 0.0}
BARS = {"precision_vs_contact": 0.8, "recall_vs_contact": 0.8, "vs_content": 0.5, "path_mean_cm": 5.0, "sa": 0.8,
        "fv_ratio": 1.3}


@contextlib.contextmanager
def realise_floor(floor: str | None):
    """``transfer_motion(realise_contacts=True)`` with its feet solve's floor ``floor`` (None: the library's)."""
    from jaxcontact import pipeline

    kept = pipeline.REALISE_FEET_FLOOR
    pipeline.REALISE_FEET_FLOOR = kept if floor is None else floor
    try:
        yield
    finally:
        pipeline.REALISE_FEET_FLOOR = kept


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("val", "test"), default="test")
    ap.add_argument("--pairs", type=int, help="the first N disagreeing pairs (default all)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    tm, clf = jc.load_transfer(), clf_model.load()
    m = tm.manifold
    enc = lambda motion: encode_motion(motion, m.profile)  # noqa: E731
    held = {}
    for s in sources(args.split, m):
        held.setdefault(s.style, []).append(s)
    normals = sorted(held["normal"], key=lambda s: s.path)
    others = sorted((s for k, v in held.items() if k != "normal" for s in v), key=lambda s: s.path)
    loaded = {s.path: jc.load_bvh(s.path) for s in normals + others}
    clips = {p: enc(mo) for p, mo in loaded.items()}
    pairs = []
    for n in normals:
        for o in others:
            c, k = clips[n.path], clips[o.path]
            if k.num_frames < c.num_frames:
                continue
            pr = contact_precision_recall([k.contacts[: c.num_frames]], [c.contacts])
            if pr.precision <= 0.5 and pr.recall <= 0.5:
                pairs.append((n, o, pr.precision, pr.recall))
    pairs = pairs[: args.pairs]
    print(f"{len(pairs)} disagreeing pairs", flush=True)
    variants = {"paper rules": {"rules": jc.InferenceRules.paper()}, "bundled": {},
                "bundled, feet realised": {"realise_contacts": True, "floor": "own"},
                "bundled, feet realised, floor kept": {"realise_contacts": True, "floor": "kept"}}
    rows = []
    for n, o, p0, r0 in pairs:
        c, k = clips[n.path], clips[o.path]
        target = k.contacts[: c.num_frames]
        row = {"content": n.path.split("/")[-1], "contact": o.path.split("/")[-1], "style_label": o.style,
               "footfalls_vs_each_other": [p0, r0], "variants": {}}
        for name, kw in variants.items():
            t = time.perf_counter()
            kw = dict(kw)
            with realise_floor(kw.pop("floor", None)):
                w = enc(jc.transfer_motion(loaded[n.path], loaded[o.path], weights=WEIGHTS, model=tm, **kw))
            a = contact_precision_recall([w.contacts], [target])
            feet = list(c.joint_index().feet)
            rest = np.asarray(foot_rest_heights(c.positions, feet))
            floor = np.asarray(contacts_from_rest(w.positions, feet, rest)).astype(np.float32)
            af = contact_precision_recall([floor], [target])
            b = contact_precision_recall([w.contacts], [c.contacts])
            d = np.linalg.norm(ground_path(w) - ground_path(c), axis=-1)
            top = clf.labels[int(np.argmax(np.asarray(clf_model.clip_logits(clf, w.features))))]
            row["variants"][name] = {"precision_vs_contact": a.precision, "recall_vs_contact": a.recall,
                                     "precision_vs_content": b.precision, "recall_vs_content": b.recall,
                                     "precision_vs_contact_content_floor": af.precision,
                                     "recall_vs_contact_content_floor": af.recall,
                                     "rest_sink_cm": float(np.max(rest - np.asarray(foot_rest_heights(w.positions, feet)))),
                                     "path_mean_cm": float(d.mean()), "path_max_cm": float(d.max()),
                                     "sa": bool(top == o.style), "fv_ratio": clip_skating(w) / max(clip_skating(c), 1e-9),
                                     "seconds": round(time.perf_counter() - t, 1)}
        rows.append(row)
        print(f"{row['contact']:<34} onto {row['content']:<32} " + "  ".join(
            f"{v}: {r['precision_vs_contact']:.2f}/{r['recall_vs_contact']:.2f}" for v, r in row["variants"].items()),
            flush=True)
    keys = ("precision_vs_contact", "recall_vs_contact", "precision_vs_content", "recall_vs_content",
            "precision_vs_contact_content_floor", "recall_vs_contact_content_floor", "rest_sink_cm", "path_mean_cm", "path_max_cm", "sa", "fv_ratio", "seconds")
    summary = {v: {k: float(np.mean([r["variants"][v][k] for r in rows])) for k in keys} for v in variants}
    res = {"command": f"python experiments/contact_dial.py --split {args.split}"
                      + (f" --pairs {args.pairs}" if args.pairs else ""),
           "split": args.split, "weights": WEIGHTS, "bars": BARS, "pairs": len(rows), "summary": summary, "rows": rows,
           "seconds": round(time.perf_counter() - t0, 1)}
    run = f"contact-dial-{args.split}"
    write_json(run_dir("control", run) / "result.json", json_safe(res))
    record_run("control", run, status="study", recipe="the contact dial at 1 on whole walks whose footfalls disagree "
               "with the content's: the paper's z_ct route, the bundled timing dial, and the feet realised",
               command=res["command"])
    for v, s in summary.items():
        print(f"{v:<24} vs contact {s['precision_vs_contact']:.3f}/{s['recall_vs_contact']:.3f}  vs content "
              f"{s['precision_vs_content']:.3f}/{s['recall_vs_content']:.3f}  from the content's floor "
              f"{s['precision_vs_contact_content_floor']:.3f}/{s['recall_vs_contact_content_floor']:.3f}  sink "
              f"{s['rest_sink_cm']:.1f} cm  path {s['path_mean_cm']:.1f} "
              f"(max {s['path_max_cm']:.1f}) cm  SA {s['sa']:.2f}  Fv {s['fv_ratio']:.2f}x  {s['seconds']:.1f} s")


if __name__ == "__main__":
    main()
