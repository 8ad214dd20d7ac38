"""Speed scaling against the data (issue "Contacts that happen", item 5).

    python experiments/speed_scaling.py [--split test] [--clips N] [--stance fit [--stance-steps N]]
    python experiments/speed_scaling.py --write-fit    # the bundled relation, jaxcontact/data/stance_speed.json

In the data a leg's stance share falls as walking speed rises. (1) The relation is fitted on the Bandai-Namco
training walks (straight walks, every style, whole clips): stance share = a + b · mean ground speed, by least
squares, with its Pearson r and the residual spread, the spread a real walk has around the fit. (2) Each walk of
the split is written by :func:`jaxcontact.project_motion` with ``speed`` ×0.5, ×0.75, ×1, ×1.25 and ×1.5 (the
bundled manifold, its own rules), re-read from the written animation (labels at the rule the fit used) and
compared with the fit at the written walk's own speed, and its distance travelled with the input's × the
factor. Both label rules are reported: the bundled one (ε_v 1 cm², ε_H 5 cm) and the gait-checked one of
``experiments/gait_shares.py`` (ε_v 12 cm², ε_H 3 cm), each with its own fit. With ``--stance fit`` each walk is
asked for the bundled fit's stance share at its new speed (``project_motion(stance="fit")``, a departure: a feet
solve). Each written walk's foot skating (Fv) is reported against its input's, and the floor its encoding finds
against the input's (a foot pushed through the floor lowers it; a figure lifted off the floor raises it). Writes
``experiments/results/control/speed-scaling-<split>[-stance-fit]/result.json``.
"""

import argparse
import time

import numpy as np
from common import ROOT, record_run, run_dir, write_json
from control import walks

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact.control import speed as sp
from jaxcontact.control.speed import StanceFit, save_stance_fit
from jaxcontact.core.checks import json_safe
from jaxcontact.metrics import clip_foot_skating
from jaxcontact.representation import contacts as ct
from jaxcontact.representation.clip import encode_motion

FACTORS = (0.5, 0.75, 1.0, 1.25, 1.5)
BUNDLED = "bundled (1 cm², 5 cm above rest)"
RULES = {BUNDLED: (ct.EPS_V, ct.EPS_H), "gait-checked (12 cm², 3 cm above rest)": (12.0, 3.0)}
BAR = {"stance_share_from_fit": 0.04, "distance_ratio": 0.05}


def path_length(root_pos):
    """Ground distance travelled (cm) along a root path ``(F, 3)``."""
    return float(np.sum(np.linalg.norm(np.diff(np.asarray(root_pos)[:, [0, 2]], axis=0), axis=-1)))


def speed_of(clip):
    """Mean ground speed (cm/s) of a clip at 30 fps."""
    return sp.ground_speed(clip.encoded.root_pos)


def fit(clips):
    v = np.array([speed_of(c) for c in clips])
    st = np.array([float(c.contacts.mean()) for c in clips])
    b, a = np.polyfit(v, st, 1)
    res = st - (a + b * v)
    return {"clips": len(v), "intercept": float(a), "per_100_cm_s": float(b * 100), "pearson_r": float(np.corrcoef(v, st)[0, 1]),
            "residual_sd": float(res.std(ddof=2)), "speed_cm_s_range": [float(v.min()), float(v.max())]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("val", "test"), default="test")
    ap.add_argument("--clips", type=int, help="the first N walks of the split (default: all)")
    ap.add_argument("--stance", choices=("none", "fit"), default="none",
                    help="project_motion's stance: none (the paper's, the manifold decodes the legs) or fit (a departure: "
                         "the stance share of the bundled fit asked of the written feet)")
    ap.add_argument("--stance-steps", type=int, help="the stance solve's most steps (default: the library's "
                    "STANCE_STEPS)")
    ap.add_argument("--write-fit", action="store_true",
                    help="fit the bundled rule's relation on the training walks, write jaxcontact/data/stance_speed.json "
                         "and stop")
    args = ap.parse_args()
    if args.stance_steps is not None:
        sp.STANCE_STEPS = args.stance_steps
    m = jc.load_manifold()
    train = walks("train")
    if args.write_fit:
        ev, eh = RULES[BUNDLED]
        f = fit([encode_motion(jc.load_bvh(s.path), m.profile, eps_v=ev, eps_h=eh, source=s.path) for s in train])
        sf = StanceFit(f["intercept"], f["per_100_cm_s"] / 100, f["pearson_r"], f["residual_sd"],
                       tuple(f["speed_cm_s_range"]), ev, eh, f["clips"],
                       "fitted by python experiments/speed_scaling.py --write-fit on the Bandai-Namco training walks "
                       "(straight walks, every style, whole clips; CC BY-NC 4.0 data), labelled by the bundled rule")
        save_stance_fit(sf, ROOT / "jaxcontact" / "data" / "stance_speed.json")
        print(sf)
        return
    fits = {}
    for name, (ev, eh) in RULES.items():
        fits[name] = fit([encode_motion(jc.load_bvh(s.path), m.profile, eps_v=ev, eps_h=eh, source=s.path) for s in train])
    srcs = walks(args.split)[: args.clips]
    rows = []
    for n, src in enumerate(srcs):
        motion = jc.load_bvh(src.path)
        row = {"clip": src.path.split("/")[-1], "factors": {}}
        inputs = {name: encode_motion(motion, m.profile, eps_v=ev, eps_h=eh, source=src.path) for name, (ev, eh) in RULES.items()}
        d_in = path_length(next(iter(inputs.values())).encoded.root_pos)
        fv_in = clip_foot_skating(inputs[BUNDLED])
        floor_in = float(inputs[BUNDLED].encoded.floor)
        row["input"] = {name: {"speed_cm_s": speed_of(c), "stance_share": float(c.contacts.mean())} for name, c in inputs.items()}
        t = time.perf_counter()
        for k in FACTORS:
            t_k = time.perf_counter()
            out, rep = jc.project_motion(motion, speed=k, model=m, stance=None if args.stance == "none" else "fit",
                                         report=True)
            t_k = time.perf_counter() - t_k
            got = {}
            for name, (ev, eh) in RULES.items():
                w = encode_motion(out, m.profile, eps_v=ev, eps_h=eh)
                f = fits[name]
                v = speed_of(w)
                pred = f["intercept"] + f["per_100_cm_s"] / 100 * v
                got[name] = {"speed_cm_s": v, "stance_share": float(w.contacts.mean()), "fit_at_this_speed": pred,
                             "off_fit": float(w.contacts.mean()) - pred}
            w0 = encode_motion(out, m.profile)
            row["factors"][f"{k:g}"] = {"distance_ratio": path_length(w0.encoded.root_pos) / max(k * d_in, 1e-6),
                                        "foot_skating_ratio": clip_foot_skating(w0) / max(fv_in, 1e-9),
                                        "floor_shift_cm": float(w0.encoded.floor) - floor_in,
                                        "stance_asked": rep.stance_asked, "feet_steps": rep.feet_steps,
                                        "beyond_fit": rep.beyond_fit, "seconds": round(t_k, 2), **got}
        row["seconds"] = round(time.perf_counter() - t, 1)
        rows.append(row)
        print(f"{n + 1}/{len(srcs)} {row['clip']}: " + "  ".join(
            f"x{k}: d {row['factors'][k]['distance_ratio']:.3f} st {row['factors'][k][next(iter(RULES))]['stance_share']:.2f}"
            for k in row["factors"]) + f"  ({row['seconds']} s)", flush=True)
    totals = {}
    for k in (f"{k:g}" for k in FACTORS):
        t = {"distance_ratio_mean": float(np.mean([r["factors"][k]["distance_ratio"] for r in rows])),
             "distance_within_5pct": sum(abs(r["factors"][k]["distance_ratio"] - 1) <= BAR["distance_ratio"] for r in rows),
             "foot_skating_ratio_median": float(np.median([r["factors"][k]["foot_skating_ratio"] for r in rows])),
             "foot_skating_within_1.3": sum(r["factors"][k]["foot_skating_ratio"] <= 1.3 for r in rows),
             "floor_shift_cm_median": float(np.median([r["factors"][k]["floor_shift_cm"] for r in rows])),
             "floor_within_1cm": sum(abs(r["factors"][k]["floor_shift_cm"]) <= 1.0 for r in rows),
             "feet_steps_median": float(np.median([r["factors"][k]["feet_steps"] for r in rows])),
             "seconds_median": float(np.median([r["factors"][k]["seconds"] for r in rows])),
             "beyond_fit": sum(bool(r["factors"][k]["beyond_fit"]) for r in rows)}
        for name in RULES:
            off = np.array([r["factors"][k][name]["off_fit"] for r in rows])
            t[name] = {"stance_share_mean": float(np.mean([r["factors"][k][name]["stance_share"] for r in rows])),
                       "fit_mean": float(np.mean([r["factors"][k][name]["fit_at_this_speed"] for r in rows])),
                       "off_fit_mean": float(off.mean()), "within_0.04": int(np.sum(np.abs(off) <= BAR["stance_share_from_fit"]))}
        totals[k] = t
    real_off = {name: float(np.mean([abs(r["input"][name]["stance_share"] - fits[name]["intercept"]
                                         - fits[name]["per_100_cm_s"] / 100 * r["input"][name]["speed_cm_s"]) <= 0.04
                                     for r in rows])) for name in RULES}
    cmd = (f"python experiments/speed_scaling.py --split {args.split}" + (f" --clips {args.clips}" if args.clips else "")
           + (" --stance fit" if args.stance == "fit" else "")
           + (f" --stance-steps {args.stance_steps}" if args.stance_steps is not None else ""))
    name = (f"speed-scaling-{args.split}" + ("-stance-fit" if args.stance == "fit" else "")
            + (f"-steps-{args.stance_steps}" if args.stance_steps is not None else ""))
    write_json(run_dir("control", name) / "result.json", json_safe({
        "command": cmd, "fits": fits, "bars": BAR, "walks": len(rows), "totals": totals,
        "inputs_within_0.04_of_fit": real_off, "clips": rows}))
    for k, t in totals.items():
        print(f"x{k}: distance {t['distance_ratio_mean']:.3f} ({t['distance_within_5pct']}/{len(rows)} within 5 %)  "
              f"Fv median {t['foot_skating_ratio_median']:.2f}x ({t['foot_skating_within_1.3']} within 1.3x)  "
              f"floor {t['floor_shift_cm_median']:+.2f} cm ({t['floor_within_1cm']} within 1 cm)  " + "  ".join(
            f"{name.split(' ')[0]}: stance {t[name]['stance_share_mean']:.3f} fit {t[name]['fit_mean']:.3f} "
            f"({t[name]['within_0.04']}/{len(rows)} within 0.04)" for name in RULES))
    print("real walks within 0.04 of their fit:", real_off)
    first = next(iter(RULES))
    record_run("control", name, status="study", command=cmd,
               recipe="project_motion with speed x0.5-x1.5" + (" and stance='fit'" if args.stance == "fit" else "")
                      + " on the split's walks: stance share against the training walks' "
                      "fit at the written speed, distance against the scaled distance",
               headline="stance share (fit at its speed; walks within 0.04), distance ratio, bundled labels: " + "; ".join(
                   f"x{k} {t[first]['stance_share_mean']:.3f} ({t[first]['fit_mean']:.3f}; {t[first]['within_0.04']}/{len(rows)}), "
                   f"{t['distance_ratio_mean']:.3f}"
                   for k, t in totals.items()))


if __name__ == "__main__":
    main()
