"""Contact edits judged per requested event on the written animation (issue "Contacts that happen").

    python experiments/edit_events.py --split val --clips 8 --edit add-steps-1    # choose settings here
    python experiments/edit_events.py --split test --clips 10 --edit add-steps-1  # report here, once

Each walk (the straight walks of Bandai-Namco 1 and 2, whole clips at 30 fps; validation takes are the
bundled manifold's own held-out takes, test takes the dataset's held-out split, as in
``experiments/control.py``) is edited by :func:`jaxcontact.edit_motion` with the ``feet`` objective, whose
report also judges the Eq. 6 solution it starts from (the paper's objective, ``fdelta``), the shifted start
alone and the input as it is. An edit is realised when every requested touch-down and lift-off is in the
labels of the animation as written (within 3 frames; a removed event when the foot holds its state across
it). Writes ``experiments/results/control/edit-events/<split>-<edit>/result.json`` with one row per walk and
the totals, and the foot skating Fv of each written animation against its input's.
"""

import argparse
import functools
import time

import numpy as np
from common import RESULTS, clip_skating, write_json
from control import walks

import jaxcontact as jc
from jaxcontact import control
from jaxcontact.pipeline import edit_motion, model_clip
from jaxcontact.representation.clip import encode_motion

EDITS = {"add-steps-1": functools.partial(control.add_steps, n=1), "add-steps-2": functools.partial(control.add_steps, n=2),
         "remove-steps-1": functools.partial(control.remove_steps, n=1), "switch-legs": control.switch_legs}
ROWS = ("no_edit", "shifted_start", "eq6", "feet")


def other_swings_rise(own, written, feet, asked) -> float | None:
    """The median over the input's own swings that no asked swing overlaps of how much higher the written foot's
    lower joint (ankle or toe) rises in them than the input's (cm, both from the input's rest heights): the gait
    the edit should leave as it was."""
    from jaxcontact.control import runs
    from jaxcontact.representation.contacts import foot_rest_heights

    rest = np.asarray(foot_rest_heights(own.positions, feet))
    h_in = np.asarray(own.positions)[:, feet, 1] - rest
    h_out = np.asarray(written.positions)[:, feet, 1] - rest
    rises = []
    for leg in (0, 1):
        for v, a, b in runs(own.contacts[:, leg]):
            if v or any(c.leg == ("left", "right")[leg] and c.start < b and a < c.stop for c in asked):
                continue
            peak = lambda h: float(np.minimum(h[a:b, 2 * leg], h[a:b, 2 * leg + 1]).max())  # noqa: E731
            rises.append(peak(h_out) - peak(h_in))
    return float(np.median(rises)) if rises else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("val", "test"), required=True)
    ap.add_argument("--clips", type=int, help="the first N walks of the split (default: all)")
    ap.add_argument("--edit", choices=tuple(EDITS), default="add-steps-1")
    ap.add_argument("--feet-steps", type=int)
    ap.add_argument("--feet-lam", type=float, help="the path's weight in the feet objective (default: Eq. 6's λ)")
    ap.add_argument("--feet-stance", choices=("log", "squared"), help="the feet objective's stance term (default: the "
                    "library's)")
    ap.add_argument("--feet-path", choices=("written", "hip"), help="the path the feet objective keeps (default: the "
                    "library's)")
    ap.add_argument("--feet-mu", type=float, help="the feet's slide weight in the feet objective (default: the library's)")
    ap.add_argument("--feet-floor", choices=("own", "kept"), help="what the feet objective's height test measures from "
                    "(default: the library's)")
    ap.add_argument("--feet-swing", choices=("squared", "log"), help="the feet objective's swing term (default: the "
                    "library's)")
    ap.add_argument("--feet-frames", choices=("events", "all", "stances"), help="the frames the feet objective asks (default: the "
                    "library's)")
    ap.add_argument("--feet-swing-weight", type=float, help="the feet objective's swing term's weight (default: the "
                    "library's)")
    ap.add_argument("--feet-other-swings", type=float, help="with --feet-frames all, the swing term's weight on the "
                    "walk's other swings (default: the library's)")
    ap.add_argument("--feet-stop", action="store_true", help="stop the feet solve once the written animation realises "
                                                             "the edit (checked every 40 steps)")
    ap.add_argument("--lock-feet", action="store_true", help="plant the written feet by IK on their own stance "
                    "frames (edit_motion(lock_feet=True), a post-process)")
    ap.add_argument("--feet-settings", choices=("default", "by-edit"), default="default",
                    help="where the feet options not given come from: the library's defaults for every pattern (this "
                    "script's default, as every stored run was made), or by-edit, the added-steps settings where the "
                    "pattern only adds steps (edit_motion's default since 2026-12-25)")
    ap.add_argument("--tag", help="a suffix of the run's folder naming a change of the library's own rules (the "
                    "folder before it holds the earlier rule's run)")
    args = ap.parse_args()
    m, f = jc.load_manifold(), jc.load_fdelta()
    srcs = walks(args.split)[: args.clips]
    per_clip = []
    for n, src in enumerate(srcs):
        motion = jc.load_bvh(src.path)
        t = time.perf_counter()
        edited, res = edit_motion(motion, EDITS[args.edit], model=m, fdelta=f, objective="feet",
                                  feet_steps=args.feet_steps, feet_lam=args.feet_lam, feet_stop=args.feet_stop,
                                  feet_stance=args.feet_stance, feet_path=args.feet_path, feet_mu=args.feet_mu,
                                  feet_floor=args.feet_floor, feet_swing=args.feet_swing, feet_frames=args.feet_frames, feet_swing_weight=args.feet_swing_weight,
                                  feet_other_swings=args.feet_other_swings, feet_settings=args.feet_settings,
                                  lock_feet=args.lock_feet, source=src.path)
        seconds = time.perf_counter() - t
        written = encode_motion(edited, m.profile)
        own = model_clip(motion, m, src.path)
        feet = list(own.joint_index().feet)
        other_rise = other_swings_rise(own, written, feet, res.swings)
        row = {"clip": src.path.split("/")[-1], "frames": int(written.num_frames), "events": len(res.events),
               "seconds": round(seconds, 1), "feet_steps": res.solver["feet_steps"], "path_max_cm": res.path_max_cm, "path_mean_cm": res.path_mean_cm,
               "route_max_cm": res.route_max_cm, "time_lost_s": res.time_lost_s,
               "fv_written": clip_skating(written), "fv_input": clip_skating(own),
               # where the written feet stand: the floor its encoding finds against the input's, and how far its lowest
               # foot joint goes below the input's floor (a foot through the floor lowers the floor the labels use)
               "floor_shift_cm": float(written.encoded.floor) - float(own.encoded.floor),
               "below_input_floor_cm": max(0.0, float(own.encoded.floor) - float(np.asarray(written.positions)[:, feet, 1].min())),
               "feet": {"realised": res.realised, "events_realised": res.events_realised,
                        "label_precision": res.label_precision, "label_recall": res.label_recall},
               "feet_on_input_rest": {"realised": res.realised_on_input_rest, "events_realised": res.events_on_input_rest},
               "rest_drop_cm": res.rest_drop_cm, "sunk_joint": res.sunk_joint, "floor_kept": res.floor_kept,
               # each asked swing: does the written foot leave the floor (its lower joint above 5 cm from the input's
               # rest) — the labels also read a foot moving fast along the floor as off it
               "swings": [c._asdict() for c in res.swings], "lifted": res.lifted, "holds": res.holds,
               # the walk's own swings the edit leaves: how much higher the written foot rises in them (median, cm)
               "other_swings_rise_cm": other_rise,
               **{k: res.baselines[k] for k in ("no_edit", "shifted_start", "eq6")},
               "missed": [e._asdict() for e in res.missed()]}
        per_clip.append(row)
        print(f"{n + 1}/{len(srcs)} {row['clip']}: " + "  ".join(
            f"{k} {row[k]['events_realised']}/{row['events']}" for k in ROWS)
            + f"  on input rest {row['feet_on_input_rest']['events_realised']}/{row['events']}"
            + f"  swings lifted {sum(c['lifted'] for c in row['swings'])}/{len(row['swings'])}"
            + f"  holds {row['holds']}"
            + f"  path {row['path_max_cm']:.1f} cm  Fv {row['fv_written'] / max(row['fv_input'], 1e-9):.2f}x"
              f"  floor {row['floor_shift_cm']:+.1f} cm  ({seconds:.0f} s)", flush=True)
    totals = {}
    for k in ROWS:
        totals[k] = {"clips_realised": sum(r[k]["realised"] for r in per_clip), "clips": len(per_clip),
                     "events_realised": sum(r[k]["events_realised"] for r in per_clip),
                     "events": sum(r["events"] for r in per_clip)}
    totals["feet_on_input_rest"] = {"clips_realised": sum(r["feet_on_input_rest"]["realised"] for r in per_clip),
                                    "clips": len(per_clip),
                                    "events_realised": sum(r["feet_on_input_rest"]["events_realised"] for r in per_clip),
                                    "events": sum(r["events"] for r in per_clip)}
    totals["swings_lifted"] = {"clips_lifted": sum(r["lifted"] for r in per_clip), "clips": len(per_clip),
                               "swings_lifted": sum(c["lifted"] for r in per_clip for c in r["swings"]),
                               "swings": sum(len(r["swings"]) for r in per_clip)}
    rise = [r["other_swings_rise_cm"] for r in per_clip if r.get("other_swings_rise_cm") is not None]
    totals["other_swings_rise_cm_median"] = float(np.median(rise)) if rise else None
    totals["holds"] = {"clips": len(per_clip), "clips_holding": sum(r["holds"] for r in per_clip)}
    totals["rest_drop_cm_max"] = float(max(r["rest_drop_cm"] for r in per_clip))
    totals["floor_kept"] = sum(r["floor_kept"] for r in per_clip)
    totals["path_max_cm"] = float(max(r["path_max_cm"] for r in per_clip))
    totals["path_within_5cm"] = sum(r["path_max_cm"] <= 5.0 for r in per_clip)
    totals["route_max_cm"] = float(max(r["route_max_cm"] for r in per_clip))
    totals["time_lost_s_median"] = float(np.median([r["time_lost_s"] for r in per_clip]))
    totals["fv_ratio_median"] = float(np.median([r["fv_written"] / max(r["fv_input"], 1e-9) for r in per_clip]))
    totals["fv_within_1.3"] = sum(r["fv_written"] / max(r["fv_input"], 1e-9) <= 1.3 for r in per_clip)
    totals["seconds_median"] = float(np.median([r["seconds"] for r in per_clip]))
    totals["floor_shift_cm_median"] = float(np.median([r["floor_shift_cm"] for r in per_clip]))
    totals["floor_within_1cm"] = sum(abs(r["floor_shift_cm"]) <= 1.0 for r in per_clip)
    totals["below_input_floor_cm_max"] = float(max(r["below_input_floor_cm"] for r in per_clip))
    name = (f"{args.split}-{args.edit}" + (f"-feet-steps-{args.feet_steps}" if args.feet_steps is not None else "")
            + (f"-feet-lam-{args.feet_lam:g}" if args.feet_lam is not None else "")
            + (f"-feet-stance-{args.feet_stance}" if args.feet_stance else "")
            + (f"-feet-path-{args.feet_path}" if args.feet_path else "")
            + (f"-feet-mu-{args.feet_mu:g}" if args.feet_mu is not None else "")
            + (f"-feet-floor-{args.feet_floor}" if args.feet_floor else "")
            + (f"-feet-swing-{args.feet_swing}" if args.feet_swing else "")
            + (f"-feet-frames-{args.feet_frames}" if args.feet_frames else "")
            + (f"-feet-swing-weight-{args.feet_swing_weight:g}" if args.feet_swing_weight is not None else "")
            + (f"-feet-other-swings-{args.feet_other_swings:g}" if args.feet_other_swings is not None else "") + ("-feet-stop" if args.feet_stop else "") + ("-lock-feet" if args.lock_feet else "")
            + ("-feet-settings-by-edit" if args.feet_settings == "by-edit" else "") + (f"-{args.tag}" if args.tag else ""))
    out = RESULTS / "control" / "edit-events" / name / "result.json"
    write_json(out, jc.core.checks.json_safe({
        "command": f"python experiments/edit_events.py --split {args.split}"
                   + (f" --clips {args.clips}" if args.clips else "") + f" --edit {args.edit}"
                   + (f" --feet-steps {args.feet_steps}" if args.feet_steps is not None else "")
                   + (f" --feet-lam {args.feet_lam:g}" if args.feet_lam is not None else "")
                   + (f" --feet-stance {args.feet_stance}" if args.feet_stance else "")
                   + (f" --feet-path {args.feet_path}" if args.feet_path else "")
                   + (f" --feet-mu {args.feet_mu:g}" if args.feet_mu is not None else "")
                   + (f" --feet-floor {args.feet_floor}" if args.feet_floor else "")
                   + (f" --feet-swing {args.feet_swing}" if args.feet_swing else "")
                   + (f" --feet-frames {args.feet_frames}" if args.feet_frames else "")
                   + (f" --feet-swing-weight {args.feet_swing_weight:g}" if args.feet_swing_weight is not None else "")
                   + (f" --feet-other-swings {args.feet_other_swings:g}" if args.feet_other_swings is not None else "")
                   + (" --feet-stop" if args.feet_stop else "") + (" --lock-feet" if args.lock_feet else "")
                   + (" --feet-settings by-edit" if args.feet_settings == "by-edit" else "")
                   + (f" --tag {args.tag}" if args.tag else ""),
        "rows": {"no_edit": "the input as it is", "shifted_start": "the Eq. 6 start decoded, no solve",
                 "eq6": "Eq. 6 through f_δ (the paper's objective; this project's shifted start and smooth changes)",
                 "feet": "Eq. 6, then the written animation's soft labels over the hip and latents (a departure)",
                 "feet_on_input_rest": "the feet row judged with the written feet measured from the input's rest heights",
                 "swings_lifted": "asked swings in which the written foot's lower joint clears 5 cm above the input's rest",
                 "holds": "walks whose edit is realised by both judgements with every asked swing lifted and no foot "
                          "joint's rest height more than 1 cm below the input's (EditResult.holds; the floor condition "
                          "since 2026-12-25, later: result files written before it lack floor_kept)"},
        "tolerance_frames": 3, "totals": totals, "clips": per_clip}))
    print(out)
    for k in ROWS:
        t = totals[k]
        print(f"{k:>14}: {t['clips_realised']}/{t['clips']} walks realised, {t['events_realised']}/{t['events']} events")
    t = totals["feet_on_input_rest"]
    print(f"feet, on the input's rest heights: {t['clips_realised']}/{t['clips']} walks realised, "
          f"{t['events_realised']}/{t['events']} events; a foot joint's rest height fell up to {totals['rest_drop_cm_max']:.1f} cm")
    t = totals["swings_lifted"]
    print(f"asked swings lifting the foot: {t['swings_lifted']}/{t['swings']} ({t['clips_lifted']}/{t['clips']} walks); the "
          f"edit holding (both judgements, every swing lifted, the floor kept): "
          f"{totals['holds']['clips_holding']}/{len(per_clip)} walks (floor kept on {totals['floor_kept']})")
    print(f"path max {totals['path_max_cm']:.1f} cm ({totals['path_within_5cm']} within 5 cm), Fv median "
          f"{totals['fv_ratio_median']:.2f}x ({totals['fv_within_1.3']} within 1.3x), floor shift median {totals['floor_shift_cm_median']:+.2f} cm "
          f"({totals['floor_within_1cm']} within 1 cm), lowest foot {totals['below_input_floor_cm_max']:.1f} cm below the "
          "input's floor")


if __name__ == "__main__":
    main()
