"""Releasing a generator (``python experiments/transfer.py bundle | recard``): its file and the style
classifier's exported into the package with their model cards, the commands that trained it, and the numbers
the test suite re-checks on its subset of held-out takes."""

from pathlib import Path

from common import RUNS, bandai_folders, record_run, run_dir, write_json
from transfer_common import json_load, variant

from jaxcontact import datasets as D


# what a generator's card carries of its test evaluation
HELD_OUT_KEYS = ("style", "contact", "trajectory", "zswap", "pairs", "split", "mode", "drift_gain", "trajectory_dial",
                 "contact_dial", "slow_frames")  # the last three only in evaluations made since those dials existed


def cmd_bundle(args):
    """Export the generator and the classifier into the package with their model cards, then record the
    numbers the test suite re-checks on its small subset of held-out takes."""
    import subprocess

    from common import LICENCE, ROOT

    package = ROOT / "jaxcontact" / "data" / "models"
    models = Path(args.models) if args.models else package
    _, suffix = variant(args)
    ev = json_load(run_dir("transfer", args.run) / f"eval_test{suffix}.json")
    run_cfg = json_load(RUNS / "transfer" / args.run / "config.json")
    where = "bundled" if models == package else "re-trained"  # the frozen models: the package's or those beside OUT
    through = (f"the {where} manifold" if args.manifold is None else
               f"the manifold {Path(args.manifold).name} (its card says how it was made)")
    clf_res = json_load(run_dir("transfer", f"classifier-{args.classifier}") / "result.json")
    cards = {
        "transfer": {"trained_on": "Bandai-Namco dataset 2 training split (the manifold's training takes, its "
                                   f"validation takes left out), with {through} and the {where} f_δ frozen",
                     "licence": LICENCE, "config": run_cfg["config"],  # the loss weights come with the model's info
                     "command": _train_commands(args.run),
                     "held_out": {k: ev[k] for k in HELD_OUT_KEYS if k in ev},
                     "evaluated_by": ev["command"],
                     **({} if args.manifold is None else {"manifold_made_by": json_load(
                         Path(args.manifold).with_suffix(".json"))["info"]["command"]})},
        "style-classifier": {"trained_on": "Bandai-Namco dataset 2 training split (validation takes left out)",
                             "licence": LICENCE, "command": clf_res["trained_by"],
                             "held_out": {k: clf_res["test"][k] for k in ("clip_accuracy", "window_accuracy", "clips",
                                                                          "windows", "labels", "confusion")}},
    }
    exports = [("transfer", RUNS / "transfer" / args.run, models / "transfer_bandai.msgpack")]
    if (RUNS / "classifier" / args.classifier).is_dir():  # otherwise the bundled classifier is that run's already
        exports.append(("style-classifier", RUNS / "classifier" / args.classifier, models / "style_classifier_bandai.msgpack"))
    for kind, ckpt, out in exports:
        card = run_dir("transfer", args.run if kind == "transfer" else f"classifier-{args.classifier}") / "card.json"
        write_json(card, cards[kind])
        named = ["--manifold", str(args.manifold)] if kind == "transfer" and args.manifold is not None else []
        if kind == "transfer" and args.drift_gain is not None:  # the gain its numbers were measured at
            named += ["--drift-gain", f"{args.drift_gain:g}"]
        for which in ("trajectory", "contact"):  # the dials its numbers were measured with
            if kind == "transfer" and getattr(args, f"{which}_dial") is not None:
                named += [f"--{which}-dial", getattr(args, f"{which}_dial")]
        subprocess.run(["jaxcontact", "export", kind, "--checkpoint", str(ckpt), "--card", str(card), "-o", str(out), *named],
                       check=True)
        if models == package:
            record_run("transfer", card.parent.name, status=f"shipped as {out.relative_to(ROOT)}")
    if models == package:  # the suite's subset numbers are those of the package's models
        record_reference()


def cmd_recard(args):
    """Re-write the bundled generator's model card from its run's current ``eval_test.json`` (after the
    evaluation itself changed; the parameters are not touched), with ``--trajectory-dial`` the dial its file
    carries too, then re-record the numbers the test suite re-checks."""
    import json

    from common import ROOT
    from jaxcontact.io.storage import atomic_write

    _, suffix = variant(args)
    ev = json_load(run_dir("transfer", args.run) / f"eval_test{suffix}.json")
    held = {"held_out": {k: ev[k] for k in HELD_OUT_KEYS if k in ev},
            "evaluated_by": ev["command"]}
    card_path = run_dir("transfer", args.run) / "card.json"
    write_json(card_path, {**json_load(card_path), **held})
    bundled = ROOT / "jaxcontact" / "data" / "models" / "transfer_bandai.json"
    meta = json_load(bundled)
    if meta["info"].get("command") != json_load(card_path)["command"]:
        raise SystemExit(f"{bundled} was not exported from run {args.run}")
    meta["info"].update(held)
    for which in ("trajectory", "contact"):  # the dials the card's numbers were measured with
        if getattr(args, f"{which}_dial") is not None:
            meta["settings"]["rules"].update({f"{which}_dial": getattr(args, f"{which}_dial"), "slow_frames": 31})
    atomic_write(bundled, json.dumps(meta).encode())
    record_reference()


def _train_commands(run):
    """The commands that trained ``runs/transfer/<run>``: its own and, for a run continued from another
    (``--init-from``), those of the run it started from first."""
    from jaxcontact.transfer.losses import LossWeights

    if not (RUNS / "transfer" / run / "config.json").is_file():  # a run no longer here: its card's chain
        return json_load(run_dir("transfer", run) / "card.json")["command"]
    cfg = json_load(RUNS / "transfer" / run / "config.json")
    t = cfg["train"]
    cmd = (f"jaxcontact train-transfer --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 --config {cfg['config']} "
           f"--workdir runs/transfer/{run}")
    if cfg.get("manifold"):  # trained through another manifold than the bundled one
        cmd += f" --manifold {cfg['manifold']}"
    weights = "".join(f" --loss-weight {k}={v:g}" for k, v in cfg["weights"].items()
                      if k != "style_labels" and v != getattr(LossWeights(), k))
    weights += "".join(f" --loss-weight style.{label}={w:g}" for label, w in cfg["weights"].get("style_labels", []))
    # where a continued run started: ``init_from.path`` (``init_from_path`` in runs made before it)
    origin = cfg.get("init_from", {}).get("path") or cfg.get("init_from_path")
    if origin is None:  # the configuration's recipe, with what the command line changed
        from jaxcontact.transfer import CONFIGS

        own = CONFIGS[cfg["config"]].train
        flags = (("steps", "--steps"), ("learning_rate", "--learning-rate"), ("warmup_steps", "--warmup-steps"),
                 ("seed", "--seed"))
        return cmd + "".join(f" {flag} {t[k]:g}" for k, flag in flags if t[k] != getattr(own, k)) + weights
    steps = (f" --steps {t['steps']} --learning-rate {t['learning_rate']:g} --warmup-steps {t['warmup_steps']} "
             f"--seed {t['seed']}") + weights
    meta = Path(origin).with_suffix(".json")
    if Path(origin).suffix == ".msgpack" and meta.is_file():  # an exported file: the chain it was exported with
        return f"{json_load(meta)['info']['command']} && {cmd} --init-from {origin}{steps}"
    parent = Path(origin).name  # a workdir
    return f"{_train_commands(parent)} && {cmd} --init-from runs/transfer/{parent}{steps}"


def record_reference():
    """The bundled generator and classifier on the test suite's subset of held-out takes (recorded into
    tests/data/bundled_subset_reference.json, which tests/test_bundled_models.py re-checks)."""
    import json

    import jaxcontact as jc
    from common import ROOT
    from jaxcontact.classifier import evaluate_classifier
    from jaxcontact.evaluation.transfer import evaluate_transfer

    ref_path = ROOT / "tests" / "data" / "bundled_subset_reference.json"
    ref = json.loads(ref_path.read_text())
    sources = D.discover(bandai_folders())
    by_take = {s.take: s for s in sources}
    sub = D.build_dataset(sources=[by_take[t] for t in ref["takes"]])
    model, clf = jc.load_transfer(), jc.load_style_classifier()
    c = evaluate_classifier(clf, sub, "all")
    ref["classifier"] = {k: c[k] for k in ("clip_accuracy", "window_accuracy", "clips", "windows")}
    t = evaluate_transfer(model, clf, sub, split="all", pairs=8, seed=0)
    ref["transfer"] = {"pairs": 8, "split": "all", "seed": 0, "style_1.0": t["style"]["1.0"], "zswap": t["zswap"]}
    write_json(ref_path, ref)
    print(f"recorded the bundled generator and classifier on the subset into {ref_path}")
