"""Style-transfer commands: training the generator (and, with it, its style classifier)."""

from __future__ import annotations

import dataclasses
import sys

from . import UsageError
from .data import build_dataset, run_training, replace_checked, training_start
from .rules import model_job, rule_flags, rules_of

__all__ = ["cmd_train_transfer", "cmd_train_style_classifier", "cmd_transfer", "cmd_eval_transfer"]


def cmd_train_transfer(args) -> int:
    from .. import datasets, training
    from ..fdelta import load as load_fdelta
    from ..manifold import load as load_manifold
    from ..transfer import CONFIGS, train_transfer

    training.maybe_initialize_distributed(args.distributed)
    cfg = CONFIGS[args.config]
    overrides = {k: v for k, v in (("steps", args.steps), ("learning_rate", args.learning_rate),
                                    ("warmup_steps", args.warmup_steps), ("seed", args.seed),
                                    ("checkpoint_every", args.checkpoint_every)) if v is not None}
    try:
        cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, **overrides),
                                  weights=_loss_weights(cfg.weights, args.loss_weight))
        if args.contents_from is not None:
            cfg = dataclasses.replace(cfg, contents_from=None if args.contents_from == "all" else args.contents_from)
    except ValueError as e:
        raise UsageError(f"train-transfer: {e}") from None
    if args.resume:  # before the data are read
        from ..transfer.train import resumed_config

        try:
            resumed_config(args.workdir, cfg.weights)
        except ValueError as e:
            raise UsageError(f"train-transfer: {e}") from None
    manifold = load_manifold(args.manifold)
    fdelta = load_fdelta(args.contact_net)
    from ..transfer import load as load_transfer

    start = training_start(args, "train-transfer", lambda path: load_transfer(path, manifold=manifold, fdelta=fdelta))
    keys = ("loss", "rec", "cyc", "tj", "ctt", "style") + tuple(k for k in ("foot", "latent", "latent_self") if getattr(cfg.weights, k) > 0)
    run_args = {"manifold": args.manifold, "fdelta": args.contact_net, "config": args.config,
                "data": [str(d) for d in args.data], "dataset": args.dataset}
    run_training(args, datasets.DatasetConfig(window=manifold.window), cfg.train.steps, "train transfer", keys,
                 lambda ds, report: train_transfer(ds, manifold, fdelta, args.workdir, cfg, resume=args.resume,
                                                   callback=report, init_from=start, run_args=run_args))
    return 0


def _loss_weights(weights, items):
    """``weights`` with ``NAME=VALUE`` overrides (``--loss-weight``)."""
    names = [f.name for f in dataclasses.fields(weights) if f.name != "style_labels"]
    out, by_label = {}, dict(weights.style_labels)
    for item in items:
        name, sep, value = item.partition("=")
        label = name.partition("style.")[2] if name.startswith("style.") else None
        if not sep or (name not in names and not label):
            raise ValueError(f"--loss-weight {item!r}: expected NAME=VALUE with NAME one of {', '.join(names)}, "
                             "or style.LABEL (L_style on the pairs whose style motion has that label)")
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"--loss-weight {item!r}: {value!r} is not a number") from None
        if number < 0 or (name == "path_unit_cm" and number == 0):
            raise ValueError(f"--loss-weight {item!r}: must be {'> 0' if name == 'path_unit_cm' else '>= 0'}")
        if label:
            by_label[label] = number
        else:
            out[name] = number
    return dataclasses.replace(weights, **out, style_labels=tuple(sorted(by_label.items())))


def cmd_train_style_classifier(args) -> int:
    from .. import datasets, training
    from ..classifier import CONFIGS, evaluate_classifier, load, train_classifier

    training.maybe_initialize_distributed(args.distributed)
    cfg = CONFIGS[args.config]
    overrides = {k: v for k, v in (("steps", args.steps), ("checkpoint_every", args.checkpoint_every)) if v is not None}
    cfg = dataclasses.replace(cfg, train=replace_checked("train-style-classifier", cfg.train, **overrides))
    run_args = {"config": args.config, "data": [str(d) for d in args.data], "dataset": args.dataset}
    ds = run_training(args, datasets.DatasetConfig(), cfg.train.steps, "train style classifier", ("loss", "accuracy"),
                      lambda ds, report: train_classifier(ds, args.workdir, cfg, resume=args.resume, callback=report,
                                                          run_args=run_args))
    model = load(args.workdir)
    if cfg.validation_fraction > 0:
        res = evaluate_classifier(model, ds, "val", cfg.styles_from, cfg.validation_fraction, cfg.validation_seed)
        print(f"validation takes: clip accuracy {res['clip_accuracy']:.3f} ({res['clips']} clips), "
              f"window accuracy {res['window_accuracy']:.3f}")
    return 0


def cmd_transfer(args) -> int:
    from ..io.bvh import save_bvh
    from ..pipeline import DialWeights, transfer_motion
    from ..representation.clip import encode_motion
    from ..transfer import load
    from .progress import print_result

    for name in ("style_weight", "contact_weight", "trajectory_weight"):
        w = getattr(args, name)
        if not 0.0 <= w <= 1.0:
            raise UsageError(f"--{name.replace('_', '-')} must be in [0, 1], got {w}")
    if args.realise_contacts and args.lock_feet:
        raise UsageError("--realise-contacts and --lock-feet both set the feet: give one")
    if args.realise_contacts and args.contact_weight != 1.0:
        raise UsageError(f"--realise-contacts asks for the contact motion's own footfalls: it needs --contact-weight 1, "
                         f"got {args.contact_weight:g}")
    from .skeleton import profile_of

    model, rules, skel = model_job(args, load)
    if rules.detail_legs != "all" and not rules.content_detail:  # it would change nothing: say so, do not ignore it
        raise UsageError(f"--detail-legs {rules.detail_legs} shares out the content's detail, and these rules add none: "
                         "give --content-detail D > 0 with it")
    from .progress import StageProgress

    bar = StageProgress(unit="step")  # the feet solve of --realise-contacts takes seconds
    try:
        motion, decided = transfer_motion(args.content, args.style, contact=args.contact, trajectory=args.trajectory,
                                          weights=DialWeights(args.style_weight, args.contact_weight, args.trajectory_weight),
                                          rules=rules, model=model, lock_feet=args.lock_feet,
                                          realise_contacts=args.realise_contacts, progress=bar, report=True, **skel)
    finally:
        bar.close()
    note = decided.message()
    if note:  # a dial that needs a gait found none somewhere (a kick, a bow): said, not hidden
        print(f"note: {note}", file=sys.stderr)
    save_bvh(args.output, motion)
    written = encode_motion(motion, profile_of(motion, skel), source=str(args.output))
    stance = written.contacts.mean(axis=0)
    report = {"output": str(args.output), "frames": int(written.num_frames), "joints": len(motion.skeleton.names),
              "left_stance": float(stance[0]), "right_stance": float(stance[1]),
              "style_weight": args.style_weight, "contact_weight": args.contact_weight,
              "trajectory_weight": args.trajectory_weight, **rules.to_dict(), "feet_locked": bool(args.lock_feet),
              "contacts_realised": bool(args.realise_contacts)}
    gaits = decided.to_dict()
    report["windows_without_gait"] = (gaits["no_gait"] if args.json else  # the dials that need one, each its windows
                                      ", ".join(f"{d} dial {len(w)} of {gaits['windows']}" for d, w in gaits["no_gait"].items()) or "-")
    print_result(report, args.json, width=18)
    return 0


def cmd_eval_transfer(args) -> int:
    import json

    from .. import datasets
    from ..classifier import load as load_classifier
    from ..transfer import load
    from ..core.rules import InferenceRules
    from ..evaluation.transfer import evaluate_transfer
    from ..pipeline import with_rules

    if args.pairs < 2:
        raise UsageError(f"--pairs must be at least 2, got {args.pairs}")
    rule_flags(args)
    model = load(args.checkpoint)
    model = with_rules(model, rules_of(args, model))
    clf = load_classifier(args.classifier)
    ds = build_dataset(args, datasets.DatasetConfig(window=model.window), quiet=args.json)
    res = evaluate_transfer(model, clf, ds, split=args.split, pairs=args.pairs, seed=args.seed, lock=args.lock_feet)
    if args.json:
        print(json.dumps(res))
        return 0
    keys = ("xz_cm", "angle_rad", "fmd", "sa", "contact_precision", "contact_recall", "foot_skating")
    sources = {"fdelta": "f_δ(H)", "content": "the content's contacts", "self": "their own contact labels",
               "fdelta|self": "f_δ(H) or their own contact labels"}
    locked = f"; the outputs' feet locked on {sources[args.lock_feet]}" if args.lock_feet else ""
    print(f"{res['pairs']} pairs from the {res['split']} takes, {InferenceRules.from_record(res).describe()}; "
          "Fv of the data "
          f"{res['style']['1.0']['foot_skating_data']:.3f}{locked}")
    print(f"{'':16s}" + "".join(f"{k:>18s}" for k in keys))
    rows = [(f"{e} {f}", res[e][f]) for e in ("style", "contact", "trajectory") for f in res[e]] + [("z-swap", res["zswap"])]
    for name, r in rows:
        print(f"{name:16s}" + "".join(f"{r[k]:18.3f}" if isinstance(r[k], float) else f"{'-':>18s}" for k in keys))
    return 0
