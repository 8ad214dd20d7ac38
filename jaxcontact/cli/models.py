"""Model commands: training, evaluating, sampling, projecting and exporting f_δ and the manifold."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

from . import UsageError
from .data import build_dataset, replace_checked, run_training, saved_data_config, training_start
from .progress import print_result
from .rules import model_job, rule_flags, rules_of

__all__ = ["cmd_train_contact", "cmd_eval_contact", "cmd_train_manifold", "cmd_eval_manifold", "cmd_sample",
           "cmd_project", "cmd_edit_contacts", "cmd_export"]


def _run_training(args, train_fn, cfg, desc, keys, **extra) -> int:
    """``train_fn(ds, workdir, cfg, ..., **extra)`` on the dataset of ``args``, with a step reporter."""
    run_training(args, cfg.data, cfg.train.steps, desc, keys,
                 lambda ds, report: train_fn(ds, args.workdir, cfg, resume=args.resume, callback=report,
                                             data_args={"data": [str(d) for d in args.data], "dataset": args.dataset},
                                             **extra))
    return 0


def cmd_train_contact(args) -> int:
    from .. import training
    from ..fdelta import CONFIGS, train_contact

    training.maybe_initialize_distributed(args.distributed)
    cfg = CONFIGS["paper"]
    tc = replace_checked("train-contact", cfg.train, steps=args.steps, batch_size=args.batch_size,
                         learning_rate=args.lr, seed=args.seed, checkpoint_every=args.checkpoint_every)
    cfg = dataclasses.replace(cfg, train=tc)
    return _run_training(args, train_contact, cfg, "train f_δ", ("loss", "frame_accuracy"))


def cmd_eval_contact(args) -> int:
    from ..fdelta import clip_arrays, evaluate_contact, load

    model = load(args.checkpoint)
    ds = build_dataset(args, saved_data_config(args.checkpoint), quiet=args.json)
    result = evaluate_contact(model, clip_arrays(ds, args.split), seed=args.seed)
    result["split"] = args.split
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['clips']} clips ({args.split}), {result['events']} reference events")
        print(f"  precision {result['precision']:.4f}  recall {result['recall']:.4f}")
        print(f"  with hip x U[0.5, 1.5]: precision {result['scaled_precision']:.4f}  recall {result['scaled_recall']:.4f}")
    return 0


def cmd_train_manifold(args) -> int:
    from .. import training
    from ..manifold import CONFIGS, train_manifold

    training.maybe_initialize_distributed(args.distributed)
    cfg = CONFIGS[args.config]
    cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, variant=args.variant))
    overrides = {k: v for k, v in (("steps", args.steps), ("lr_schedule", args.lr_schedule),
                                   ("final_lr_fraction", args.final_lr_fraction), ("learning_rate", args.learning_rate),
                                   ("warmup_steps", args.warmup_steps)) if v is not None}
    cfg = dataclasses.replace(cfg, train=replace_checked("train-manifold", cfg.train, **overrides))
    from ..manifold import load

    start = training_start(args, "train-manifold", load)
    if start is not None:
        try:  # before the data are read: the network must be the one this run builds
            from ..manifold.train import check_network

            check_network(start, cfg)
        except ValueError as e:
            raise UsageError(f"train-manifold: {e}") from None
    return _run_training(args, train_manifold, cfg, f"train manifold ({args.variant})",
                         ("loss", "reconstruction", "kl", "velocity_drift", "foot_contact"), init_from=start)


def cmd_eval_manifold(args) -> int:
    from ..manifold import evaluate_manifold, load

    if args.samples < 1:
        raise UsageError(f"--samples must be at least 1, got {args.samples}")
    rule_flags(args)
    model = load(args.checkpoint)
    rules = rules_of(args, model)
    ds = build_dataset(args, saved_data_config(args.checkpoint), quiet=args.json)
    res = evaluate_manifold(model, ds, split=args.split, samples=args.samples, rules=rules)
    print_result(res, args.json, width=30)
    return 0


def cmd_sample(args) -> int:
    from ..io.bvh import save_bvh
    from ..manifold import load
    from ..pipeline import sample_motion

    if args.n < 1:
        raise UsageError(f"-n must be at least 1, got {args.n}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a folder")
    model, rules, skel = model_job(args, load, output=False)
    motions = sample_motion(args.hip_from, args.n, seed=args.seed, rules=rules, model=model, **skel)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(args.hip_from).name.split(".")[0]
    for k, motion in enumerate(motions):
        save_bvh(out / f"{stem}_sample{k:02d}.bvh", motion)
    print(f"{args.n} motions following the hip of {args.hip_from} written to {out}")
    return 0


def cmd_project(args) -> int:
    from ..io.bvh import save_bvh
    from ..manifold import load
    from ..pipeline import project_motion
    from .progress import StageProgress, print_result

    if not (math.isfinite(args.speed) and args.speed > 0):
        raise UsageError(f"--speed must be a finite number > 0, got {args.speed}")
    stance = args.stance
    if stance is not None and stance != "fit":
        try:
            stance = float(stance)
        except ValueError:
            raise UsageError(f"--stance must be 'fit' or a number between 0 and 1, got {args.stance!r}") from None
        if not (math.isfinite(stance) and 0 < stance < 1):
            raise UsageError(f"--stance must be 'fit' or a number between 0 and 1, got {args.stance!r}")
    model, rules, skel = model_job(args, load)
    bar = StageProgress(unit="step")
    try:
        motion, rep = project_motion(args.file, speed=args.speed, hip_from=args.hip_from, stance=stance, rules=rules,
                                     model=model, report=True, progress=bar, **skel)
    finally:
        bar.close()
    save_bvh(args.output, motion)
    how = "".join([f", hip of {args.hip_from}" if args.hip_from else "", f", speed × {args.speed:g}" if args.speed != 1 else ""])
    result = {"output": str(args.output), **rep.to_dict(), "reconstruction": rules.mode}
    if args.json:
        print_result(result, True)
        return 0
    print(f"{args.output}: {args.file} projected onto the manifold{how} ({rules.mode}-based reconstruction)")
    left, right = rep.stance_written
    if rep.stance_asked is None:
        print(f"  stance share {left:.3f} left, {right:.3f} right at {rep.speed_cm_s:.0f} cm/s (the manifold's own)")
    else:
        print(f"  stance share {left:.3f} left, {right:.3f} right; asked {rep.stance_asked:.3f} at {rep.speed_cm_s:.0f} "
              f"cm/s ({rep.feet_steps} feet-solve steps)")
        if rep.beyond_fit and args.stance == "fit":
            print(f"jaxcontact: {rep.speed_cm_s:.0f} cm/s lies outside the walks the stance-share fit was made on; the "
                  "asked share is extrapolated", file=sys.stderr)
    return 0


def cmd_edit_contacts(args) -> int:
    """Eq. 6: new footsteps without a reference motion, judged on the written animation."""
    import functools
    import sys

    from .. import control, fdelta
    from ..io.bvh import load_bvh, save_bvh
    from ..manifold import load
    from ..pipeline import edit_motion
    from ..representation.clip import encode_motion
    from .progress import StageProgress

    for name in ("lam", "sigma", "smoothing", "feet_lam", "feet_mu", "feet_swing_weight", "feet_other_swings"):  # the feet ones only when given
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise UsageError(f"--{name.replace('_', '-')} must be a finite number >= 0, got {v}")
    if args.start == "shift" and args.smoothing == 0:
        raise UsageError("--start shift needs --smoothing > 0; the paper's per-frame problem starts from the input (--start input)")
    if args.max_steps < 1:
        raise UsageError(f"--max-steps must be at least 1, got {args.max_steps}")
    if args.feet_steps is not None and args.feet_steps < 0:
        raise UsageError(f"--feet-steps must be at least 0, got {args.feet_steps}")
    if args.objective == "feet" and args.smoothing == 0:
        raise UsageError("--objective feet searches smooth hip changes: it needs --smoothing > 0")
    for flag in ("add_steps", "remove_steps"):
        n = getattr(args, flag)
        if n is not None and not 1 <= n <= 3:
            raise UsageError(f"--{flag.replace('_', '-')} must be 1, 2 or 3, got {n}")
    from .skeleton import profile_of

    model, rules, skel = model_job(args, load)
    motion = load_bvh(args.file)
    f = fdelta.load(args.contact_checkpoint)
    frames = encode_motion(motion, profile_of(motion, skel), source=args.file).num_frames
    if frames < model.window:
        raise UsageError(f"{args.file}: {frames} frames at 30 fps; a contact edit needs at least the manifold's "
                         f"{model.window}-frame window ({model.window / 30:.2f} s)")
    if args.contacts:
        try:
            contacts = control.load_pattern(args.contacts, frames=frames)
        except ValueError as e:
            raise UsageError(str(e)) from None
    elif args.switch_legs:
        contacts = control.switch_legs
    elif args.shift is not None:
        contacts = functools.partial(control.shift_timing, frames=args.shift)
    else:
        edit = control.add_steps if args.add_steps is not None else control.remove_steps
        contacts = functools.partial(edit, n=args.add_steps or args.remove_steps)
    bar = StageProgress(unit="step")
    try:
        edited, res = edit_motion(motion, contacts, lam=args.lam, sigma=args.sigma, smoothing=args.smoothing,
                                  start=args.start, solver=args.solver, max_steps=args.max_steps,
                                  objective=args.objective, feet_steps=args.feet_steps, feet_lam=args.feet_lam,
                                  feet_stance=args.feet_stance, feet_path=args.feet_path, feet_mu=args.feet_mu,
                                  feet_floor=args.feet_floor, feet_swing=args.feet_swing, feet_frames=args.feet_frames,
                                  feet_swing_weight=args.feet_swing_weight,
                                  feet_other_swings=args.feet_other_swings, feet_settings=args.feet_settings,
                                  **({} if args.feet_stop is None else {"feet_stop": args.feet_stop}),
                                  lock_feet=args.lock_feet, rules=rules,
                                  model=model, fdelta=f, progress=bar, source=args.file, **skel)
    finally:
        bar.close()
    save_bvh(args.output, edited)
    report = {"events": f"{res.events_realised} of {len(res.events)} requested contact events in the written "
              f"animation (within {res.tolerance} frames)", **res.to_dict(), "output": str(args.output)}
    if args.json:
        print_result(report, True)
    else:
        print_edit(report)
    if res.realised and not res.solver["converged"]:
        print(f"jaxcontact: every requested contact event is in {args.output}, though the solver stopped short "
              f"({res.solver['status']})", file=sys.stderr)
    if res.realised and not res.realised_on_input_rest:  # in the labels, but only by a foot sunk below the floor
        print(f"jaxcontact: the edit is not realised in {args.output} on the input's floor: the labels show every "
              f"requested event, but the lowest foot joint went {res.rest_drop_cm:.1f} cm below the input's, which "
              f"lifts the other frames by the labelling rule; with the feet measured from the input's rest heights "
              f"{res.events_on_input_rest} of {len(res.events)} events are there", file=sys.stderr)
        return 1
    if res.realised and not res.lifted:  # in the labels, but the foot never leaves the floor (a heel rock, a slide)
        flat = "; ".join(f"{c.leg} frames {c.start}-{c.stop - 1} rises {c.peak_cm:.1f} cm" for c in res.swings if not c.lifted)
        print(f"jaxcontact: the edit is not realised in {args.output}: the labels show every requested event, but "
              f"in {sum(not c.lifted for c in res.swings)} of {len(res.swings)} asked swings the foot's lower joint "
              f"never clears {report['swing_clearance_cm']:g} cm above the input's floor ({flat}); the labels read a "
              f"foot moving fast along the "
              f"floor as off it", file=sys.stderr)
        return 1
    if res.realised and not res.floor_kept:  # every event there, with a foot pushed through the floor
        print(f"jaxcontact: the edit is not realised in {args.output}: the labels show every requested event, but "
              f"the foot joint {res.sunk_joint} rests {res.rest_drop_cm:.1f} cm below the input's floor (its lowest "
              f"frames, more than the {report['floor_sink_tolerance_cm']:g} cm allowed): the foot goes through the "
              f"floor", file=sys.stderr)
        return 1
    if not res.realised:
        missed = "; ".join(f"{e.change} {e.leg} {e.kind} at frame {e.frame}" for e in res.missed())
        print(f"jaxcontact: the edit is not realised in {args.output}: {len(res.missed())} of {len(res.events)} "
              f"requested contact events are not in its animation ({missed}); the solver: {res.solver['status']}",
              file=sys.stderr)
        return 1
    return 0


def print_edit(report: dict) -> None:
    """The edit's report as lines: the verdict, each requested event, the baselines, the solve."""
    print(f"  realised             {report['realised']}  ({report['events']})")
    found = {(r["change"], r["leg"], r["kind"], r["frame"]): r for r in report["realised_events"]}
    for e in report["requested_events"]:
        r = found.get((e["change"], e["leg"], e["kind"], e["frame"]))
        where = "" if r is None or r["found"] is None else f" (written at frame {r['found']})"
        print(f"    {e['change']:<6} {e['leg']:<5} {e['kind']:<10} frame {e['frame']:>4}  "
              f"{'realised' + where if r else 'NOT realised'}")
    print(f"  on the input's floor {report['realised_on_input_rest']}  ({report['events_on_input_rest']} of "
          f"{report['events_requested']}, the feet measured from the input's rest heights)")
    print(f"  floor kept           {report['floor_kept']}  ({report['sunk_joint']}, the foot joint that fell most, "
          f"rests {report['rest_drop_cm']:+.1f} cm below the input's; at most {report['floor_sink_tolerance_cm']:g} "
          "cm allowed)")
    if report["swings"]:
        print(f"  swings lifted        {report['swings_lifted']} of {len(report['swings'])}  (the foot's lower joint "
              f"above {report['swing_clearance_cm']:g} cm from the input's floor; peaks "
              + ", ".join(f"{c['peak_cm']:.1f}" for c in report["swings"]) + " cm)")
    fmt = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
    print(f"  labels P / R         {fmt(report['label_precision'])} / {fmt(report['label_recall'])}  (the written "
          "animation against the pattern)")
    print(f"  f_δ(ĥ) P / R         {fmt(report['target_precision'])} / {fmt(report['target_recall'])}")
    for name, b in report["baselines"].items():
        print(f"  baseline {name:<11} {b['events_realised']} of {len(report['requested_events'])} events; labels P / R "
              f"{fmt(b['label_precision'])} / {fmt(b['label_recall'])}")
    print(f"  path from input      mean {report['path_mean_cm']:.2f} cm, max {report['path_max_cm']:.2f} cm frame by frame; "
          f"route max {report['route_max_cm']:.2f} cm, arriving {abs(report['time_lost_s']):.2f} s "
          f"{'later' if report['time_lost_s'] >= 0 else 'earlier'}")
    sv = report["solver"]
    print(f"  solver               {sv['status']} after {sv['steps']} steps; f_δ agrees on {sv['agreement']:.0%} of frames")
    print(f"  seconds              {report['seconds']:.2f}")
    print(f"  output               {report['output']}")


def cmd_export(args) -> int:
    """A training workdir's checkpoint as a bundled ``.msgpack`` + ``.json`` with its model card."""
    from .. import fdelta, manifold
    from ..core.rules import EXPORT_RULES, InferenceRules
    from . import rules_by_model

    given = rule_flags(args)  # checked before anything is read
    flags = InferenceRules.flags()
    wrong = [flags[n] for n in given if n not in EXPORT_RULES.get(args.model, ())]
    if wrong:
        raise UsageError(f"{', '.join(wrong)}: not a rule the {args.model} file carries ({rules_by_model(EXPORT_RULES)})")
    card = {}
    if args.card:
        card = json.loads(Path(args.card).read_text())
        if not isinstance(card, dict):
            raise ValueError(f"{args.card}: a model card is a JSON object")
    if not Path(args.checkpoint).is_dir():
        raise NotADirectoryError(f"--checkpoint {args.checkpoint}: export reads a training workdir")
    if args.manifold is not None and args.model != "transfer":
        raise UsageError("--manifold applies to the transfer generator")
    if args.step is not None and args.model != "manifold":
        raise UsageError("--step applies to manifolds")
    if args.model in ("transfer", "style-classifier"):
        return _export_transfer_stage(args, card, given)
    if args.model == "fdelta":
        model = fdelta.load(args.checkpoint)
        info = {**{k: v for k, v in model.info.items() if k not in ("workdir", "step")}, "step": model.info["step"]}
        model = dataclasses.replace(model, info={**info, **card})
    else:
        _check_card_rules(card, given)
        model = manifold.load(args.checkpoint, step=args.step)
        model = model.with_rules(model.rules.replace(**given))
        _check_card_rules(card, model.rules, EXPORT_RULES["manifold"])
        info = {k: v for k, v in model.info.items() if k != "workdir"}
        model = dataclasses.replace(model, info={**info, **card})
    model.save(args.output)
    print(f"{args.output}: {args.model} of {args.checkpoint} (step {model.info.get('step')}) with its model card")
    return 0


def _same_manifold(path: Path, trained, out: Path) -> str:
    """The name of ``path``, a manifold file beside ``out``, after checking that it holds the weights,
    statistics and skeleton of ``trained`` (the manifold the generator was trained through)."""
    import jax

    from ..manifold import load

    if not path.is_file() or path.resolve().parent != out.resolve().parent:
        raise ValueError(f"--manifold {path}: the manifold file must already sit beside {out}")
    got = load(path)
    a, b = jax.tree_util.tree_leaves(got.params), jax.tree_util.tree_leaves(trained.params)
    same = (got.config == trained.config and tuple(got.skeleton.names) == tuple(trained.skeleton.names)
            and len(a) == len(b) and all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b))
            and all(np.array_equal(np.asarray(getattr(got, k)), np.asarray(getattr(trained, k)))
                    for k in ("feature_mean", "feature_std", "hip_std")))
    if not same:
        raise ValueError(f"--manifold {path}: not the manifold the generator was trained with (its weights, "
                         "statistics, configuration or skeleton differ)")
    return path.name


def _loss_weight_stages(workdir) -> list[dict]:
    """The loss weights and steps of each run in a generator's chain of ``--init-from`` workdirs, first run
    first (as far back as the workdirs are here)."""
    from ..training import workdir_config

    stages, seen, path = [], set(), Path(workdir)
    while path.is_dir() and (path / "config.json").is_file() and path.resolve() not in seen:
        seen.add(path.resolve())
        meta = workdir_config(path, "transfer")
        stages.insert(0, {"steps": int(meta["train"]["steps"]), "weights": meta.get("weights", {})})
        origin = (meta.get("init_from") or {}).get("path")
        if origin is None:
            break
        path = Path(origin)
    return stages


def _check_card_rules(card: dict, rules, names=None) -> None:
    """A bundled model carries the held-out numbers of its own rules: the card's must have been measured by
    ``rules`` (an InferenceRules, its fields ``names``; or the ``{field: value}`` the flags give)."""
    from ..core.rules import InferenceRules
    from ..io.bundles import card_rule_mismatches

    values = rules if isinstance(rules, dict) else {n: getattr(rules, n) for n in names}
    bad = card_rule_mismatches(card, values)
    if bad:
        flags = InferenceRules.flags()
        raise UsageError("the card's held-out numbers were measured with " + ", ".join(f"{n} {h}" for n, h, _ in bad)
                         + "; the file would carry " + ", ".join(f"{g} ({flags[n]})" for n, _, g in bad)
                         + ": a bundled model carries the numbers of its own rules")


def _export_transfer_stage(args, card, given: dict) -> int:
    """The generator (with references to, or copies of, the manifold and f_δ it was trained with) or the
    style classifier."""
    from .. import classifier, transfer
    from ..core.rules import EXPORT_RULES
    from ..fdelta.model import DEFAULT_MODEL
    from ..manifold.model import DEFAULT_MANIFOLD
    from ..training import workdir_config

    out = Path(args.output)
    if args.model == "style-classifier":
        model = classifier.load(args.checkpoint)
        model = dataclasses.replace(model, info={**{k: v for k, v in model.info.items() if k != "workdir"}, **card})
        model.save(out)
    else:
        # the dials a file carries are the given ones or the paper's; the gain, the given one or its manifold's
        given = {**{n: given.get(n, "code") for n in ("trajectory_dial", "contact_dial")}, **given}
        _check_card_rules(card, given)  # refused before the workdir is read
        model = transfer.load(args.checkpoint)
        meta = workdir_config(args.checkpoint, "transfer")
        names = []
        for key, default in (("manifold", DEFAULT_MANIFOLD), ("fdelta", DEFAULT_MODEL)):
            src = Path(meta.get(key) or default)
            same_folder = src.is_file() and src.resolve().parent == out.resolve().parent
            names.append(src.name if same_folder else None)  # None: a copy is written beside the output
        if args.manifold is not None:  # a file already exported beside OUT from the run's manifold workdir
            names[0] = _same_manifold(Path(args.manifold), model.manifold, out)
        model = model.with_rules(model.rules.replace(**given))  # all recorded in its file
        _check_card_rules(card, model.rules, EXPORT_RULES["transfer"])  # the gain known once the workdir is read
        stages = _loss_weight_stages(args.checkpoint)
        info = {**{k: v for k, v in model.info.items() if k != "workdir"},
                **({"loss_weights_by_stage": stages} if len(stages) > 1 else {})}
        model = dataclasses.replace(model, info={**info, **card})
        model.save(out, manifold_file=names[0], fdelta_file=names[1])
    print(f"{out}: {args.model} of {args.checkpoint} (step {model.info.get('step')}) with its model card")
    return 0
