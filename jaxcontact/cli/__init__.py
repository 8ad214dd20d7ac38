"""The ``jaxcontact`` command line: ``main`` and its parser; one module per command group
(:mod:`.motion`, :mod:`.data`, :mod:`.models`). Commands import what they need when they run, so
``info`` and ``contacts`` start without Flax, Optax or Orbax."""

from __future__ import annotations

import argparse
import sys

__all__ = ["main", "build_parser", "UsageError", "MANIFOLD_CONFIGS", "TRANSFER_CONFIGS", "CLASSIFIER_CONFIGS", "DATASET_NAMES",
           "PROFILE_NAMES", "add_rule_flags"]


class UsageError(ValueError):
    """An argument's value is out of range or contradicts another argument (exit status 2)."""


def check_output(path, flag: str = "-o") -> None:
    """An output file's folder must exist and the path must not be a folder (checked before any work)."""
    from pathlib import Path

    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{flag} {p}: is a folder; give a file name")
    if not p.parent.is_dir():
        raise UsageError(f"{flag} {p}: the folder {p.parent} does not exist (output folders are not created)")


# names of registries that live in heavier modules (Flax, Optax), repeated here so the parser stays light; tests
# check that they equal jaxcontact.manifold.CONFIGS, jaxcontact.transfer.CONFIGS, jaxcontact.datasets.DATASETS, the
# profiles, the variants, the contact edit's defaults and the foot lock's (the inference rules' flags, modes and dials
# come from jaxcontact.core.rules itself, which is light)
MANIFOLD_CONFIGS = ("cpu", "paper", "tiny")
TRANSFER_CONFIGS = ("cpu", "cpu-residual", "paper", "tiny")
CLASSIFIER_CONFIGS = ("default", "tiny")
DATASET_NAMES = ("bandai", "100style", "xia")
PROFILE_NAMES = ("100style", "bandai", "cmu", "mixamo", "smpl")
VARIANTS = ("sequence", "frame", "nohip")
# the Eq. 6 solve's defaults (jaxcontact.control.edit_hip's), chosen on validation walks
EDIT_LAM, EDIT_SIGMA, EDIT_SMOOTHING, EDIT_STARTS, EDIT_MAX_STEPS = 1e-3, 1.0, 3.0, ("shift", "input"), 1024
EDIT_OBJECTIVES = ("fdelta", "feet")  # jaxcontact.pipeline.OBJECTIVES, the default first
EDIT_FEET_STANCES = ("log", "squared")  # jaxcontact.control.feet.FEET_STANCE_LOSSES, the default first
EDIT_FEET_PATHS = ("hip", "written")  # jaxcontact.control.feet.FEET_PATHS, the default first
EDIT_FEET_FLOORS = ("own", "kept")  # jaxcontact.control.feet.FEET_FLOORS, the default first
EDIT_FEET_SWINGS = ("squared", "log")  # jaxcontact.control.feet.FEET_SWING_LOSSES, the default first
EDIT_FEET_FRAMES = ("events", "all", "stances")  # jaxcontact.control.feet.FEET_FRAMES_CHOICES, the default first
EDIT_FEET_SETTINGS = ("by-edit", "default")  # jaxcontact.control.feet.FEET_SETTINGS, the default first
# the foot lock's defaults (jaxcontact.representation.footlock.HALF_LIFE, RADIUS_CM)
LOCK_HALF_LIFE, LOCK_LEASH_CM = 4.0, 5.0


def add_rule_flags(s, names, *, paper: str | None = "", prefix: str = "") -> None:
    """The flags of the :class:`~jaxcontact.InferenceRules` fields ``names``, each with the flag, help and
    choices its field carries, and ``--paper-rules`` (``paper``: what its help adds; None: no such flag)."""
    import dataclasses

    from ..core.rules import PAPER_RULES, InferenceRules

    fields = {f.name: f.metadata for f in dataclasses.fields(InferenceRules)}
    for name in names:
        meta = dict(fields[name])
        flag, text = meta.pop("flag"), meta.pop("help")
        s.add_argument(flag, help=prefix + text, **meta)
    if paper is not None:
        s.add_argument("--paper-rules", action="store_true", help=f"the paper's inference rules: {PAPER_RULES}"
                       f"{paper} (refused beside the flags it sets)")


def rule_keys(*names) -> str:
    """The JSON keys of a command's rules (``names`` of :class:`~jaxcontact.InferenceRules` fields; none: all)."""
    import dataclasses

    from ..core.rules import InferenceRules

    return ", ".join(names or [f.name for f in dataclasses.fields(InferenceRules)])


def rules_by_model(table: dict) -> str:
    """``{model kind: rule fields}`` as the flags each kind takes, for a help text or a message."""
    from ..core.rules import InferenceRules

    flags = InferenceRules.flags()
    return "; ".join(f"{kind}: {', '.join(flags[n] for n in names)}" for kind, names in table.items())


GENERATOR_PAPER = " (the generator's training departures are in its weights and stay)"


def _lazy(module: str, name: str):
    """A command handler imported when the command runs."""

    def run(args):
        import importlib

        return getattr(importlib.import_module(f".{module}", __name__), name)(args)

    return run


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every command (handlers are imported when their command runs)."""
    from ..core.rules import EXPORT_RULES, RECONSTRUCTION_MODES, RUN_RULES, InferenceRules
    from ..evaluation.reproduce import RERUN

    p = argparse.ArgumentParser(prog="jaxcontact", description="Decoupled contact for motion style transfer, in JAX.")
    p.add_argument("--no-compile-cache", action="store_true",
                   help="do not use JAX's persistent compilation cache (also JAXCONTACT_COMPILATION_CACHE=off)")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("demo", help="the main job on the bundled clips: style transfer, the three dials, speed, hip swap, "
                                    "a contact edit, a projection; BVH, GIFs and an index.html")
    s.add_argument("--out", default="jaxcontact-demo", metavar="DIR", help="where to write (default ./jaxcontact-demo/)")
    s.add_argument("--seconds", type=float, default=4.0, metavar="S",
                   help="length each bundled clip is cut to (default 4; at least the model's 2 s window)")
    s.add_argument("--every", type=int, default=2, metavar="K", help="GIF: draw every K-th frame (default 2)")
    s.set_defaults(func=_lazy("demo", "cmd_demo"))

    s = sub.add_parser("info", help="describe a BVH file (joints, channels, frames, fps) or a model (.msgpack or "
                                    "training workdir: kind, configuration, rules, model card)")
    s.add_argument("file", help="a .bvh or .bvh.gz file, a model's .msgpack, or a training workdir")
    s.add_argument("--json", action="store_true", help="print JSON (a BVH's keys: frames, fps, joints, ...; a model's: "
                                                       "kind, version, model_config, arrays, settings, info)")
    s.set_defaults(func=_lazy("motion", "cmd_info"))

    s = sub.add_parser("skeleton", help="which joint of a BVH file is which body part, and its length unit")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("--json", action="store_true", help="print JSON (keys: family, joints, found_by, missing, leftover, "
                                                       "unit, cm_per_unit, unit_reason, leg_length, notes)")
    from .skeleton import add_skeleton_flags

    add_skeleton_flags(s)
    s.set_defaults(func=_lazy("skeleton", "cmd_skeleton"))

    s = sub.add_parser("contacts", help="per-leg foot contacts at 30 fps (supplement Eq. 2)")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("--dataset", choices=PROFILE_NAMES, help="skeleton profile (default: detected)")
    s.add_argument("--json", action="store_true", help="print JSON with keys fps, left, right")
    s.add_argument("--plot", metavar="OUT.png", help="write the hip velocity with the contact intervals")
    s.add_argument("--predict", action="store_true", help="contacts predicted by f_δ from the hip velocity")
    s.add_argument("--checkpoint", help="f_δ training workdir or .msgpack (default: the bundled model)")
    s.set_defaults(func=_lazy("motion", "cmd_contacts"))

    s = sub.add_parser("lock-feet", help="plant the feet by IK on a motion's contacts (a clean-up post-process, "
                       "not the paper's method)")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("-o", "--output", required=True, metavar="OUT.bvh", help="written at 30 fps on the file's own skeleton")
    s.add_argument("--dataset", choices=PROFILE_NAMES, help="skeleton profile (default: detected)")
    s.add_argument("--predict", action="store_true", help="lock on f_δ's contacts from the hip velocity instead of the labels")
    s.add_argument("--checkpoint", help="f_δ for --predict (default: the bundled model)")
    s.add_argument("--half-life", type=float, default=LOCK_HALF_LIFE, metavar="N",
                   help=f"frames over which a released foot's offset from the animation halves (default {LOCK_HALF_LIFE:g})")
    s.add_argument("--leash", type=float, default=LOCK_LEASH_CM, metavar="CM",
                   help=f"a held foot the animation moves further from than this is dragged along (default {LOCK_LEASH_CM:g} cm)")
    s.add_argument("--json", action="store_true", help="keys: output, frames, fps, contacts, left_stance, right_stance, "
                   "foot_skating_before, foot_skating_after")
    s.set_defaults(func=_lazy("motion", "cmd_lock_feet"))

    s = sub.add_parser("render", help="stick figures: a GIF / MP4 animation or a PNG film strip, feet coloured by contact")
    s.add_argument("files", nargs="+", metavar="FILE", help=".bvh or .bvh.gz files, drawn side by side")
    s.add_argument("-o", "--output", required=True, metavar="OUT.{gif,png,mp4}")
    s.add_argument("--contacts", choices=("labels", "predicted"), default="labels",
                   help="colour the feet by the drawn motion's contact labels (default) or f_δ's prediction from its hip")
    s.add_argument("--contacts-from", nargs="+", metavar="FILE.json",
                   help="colour by these patterns instead (the JSON of `contacts --json`, one per FILE)")
    s.add_argument("--fps", type=float, default=30.0, help="animation: frames per second shown (default 30)")
    s.add_argument("--every", type=int, metavar="K",
                   help="animation: draw every K-th frame (default 1); film strip: a skeleton every K frames "
                        "(default: at each contact change)")
    s.add_argument("--spread", choices=("auto", "path", "even"), default="auto",
                   help="film strip: skeletons along the root's path (path), evenly spaced (even), or evenly only for "
                        "a motion in place, whose root ends less than its height from where it started (auto, default)")
    s.add_argument("--dataset", choices=PROFILE_NAMES, help="skeleton profile (default: detected)")
    s.add_argument("--checkpoint", help="f_δ for --contacts predicted (default: the bundled model)")
    s.set_defaults(func=_lazy("motion", "cmd_render"))

    s = sub.add_parser("reconstruct", help="encode into the representation and decode back")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("--mode", choices=RECONSTRUCTION_MODES, default="velocity", help="how features become joint "
                   "rotations (default velocity, the paper's)")
    s.add_argument("--dataset", choices=PROFILE_NAMES, help="skeleton profile (default: detected)")
    s.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    s.set_defaults(func=_lazy("motion", "cmd_reconstruct"))

    s = sub.add_parser("dataset", help="build (or load from the cache) the windowed training data")
    s.add_argument("--data", nargs="+", required=True, help="folders or BVH files")
    s.add_argument("--dataset", choices=DATASET_NAMES, help="force an adapter (default: by file name)")
    s.add_argument("--window", type=int, default=64)
    s.add_argument("--stride", type=int, default=32)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--motion-puzzle-joints", action="store_true", help="CMU: keep Motion Puzzle's 21 joints")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_lazy("data", "cmd_dataset"))

    s = sub.add_parser("train-contact", help="train f_δ (hip velocity → contacts)")
    s.add_argument("--data", nargs="+", required=True, help="folders or BVH files")
    s.add_argument("--dataset", choices=DATASET_NAMES, help="force an adapter (default: detected)")
    s.add_argument("--workdir", required=True, help="checkpoints, config.json and metrics.jsonl go here")
    s.add_argument("--steps", type=int, default=20000)
    s.add_argument("--batch-size", type=int, default=256)
    s.add_argument("--lr", type=float, default=1e-4)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--checkpoint-every", type=int, default=1000)
    s.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --workdir")
    s.add_argument("--distributed", action="store_true", help="call jax.distributed.initialize() (multi-host)")
    s.set_defaults(func=_lazy("models", "cmd_train_contact"))

    s = sub.add_parser("eval-contact", help="Contact Precision-Recall of f_δ against the labels")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled model)")
    s.add_argument("--data", nargs="+", required=True, help="folders or BVH files")
    s.add_argument("--dataset", choices=DATASET_NAMES)
    s.add_argument("--split", choices=("all", "train", "test"), default="all",
                   help="evaluate every clip (default) or one part of the builder's split")
    s.add_argument("--seed", type=int, default=0, help="seed of the random hip scaling")
    s.add_argument("--json", action="store_true",
                   help=f"keys: precision, recall, scaled_precision, scaled_recall, clips, events, {rule_keys(*InferenceRules().reconstruction())}")
    s.set_defaults(func=_lazy("models", "cmd_eval_contact"))

    s = sub.add_parser("train-manifold", help="train the CVAE motion manifold")
    s.add_argument("--data", nargs="+", required=True)
    s.add_argument("--dataset", choices=DATASET_NAMES)
    s.add_argument("--config", choices=MANIFOLD_CONFIGS, default="cpu")
    s.add_argument("--variant", choices=VARIANTS, default="sequence")
    s.add_argument("--workdir", required=True)
    s.add_argument("--steps", type=int)
    s.add_argument("--lr-schedule", choices=("constant", "cosine"), help="default: the config's")
    s.add_argument("--final-lr-fraction", type=float, help="cosine: the last step's learning rate / the peak")
    s.add_argument("--learning-rate", type=float, help="peak learning rate (default: the configuration's)")
    s.add_argument("--warmup-steps", type=int, help="linear warm-up steps (default: the configuration's)")
    s.add_argument("--init-from", metavar="W",
                   help="start from this trained manifold (workdir or .msgpack) with a fresh optimiser and schedule")
    s.add_argument("--resume", action="store_true")
    s.add_argument("--distributed", action="store_true")
    s.set_defaults(func=_lazy("models", "cmd_train_manifold"))

    s = sub.add_parser("train-transfer", help="train the style-transfer generator (manifold and f_δ frozen)")
    s.add_argument("--data", nargs="+", required=True)
    s.add_argument("--dataset", choices=DATASET_NAMES)
    s.add_argument("--manifold", help="the frozen manifold: training workdir or .msgpack (default: the bundled one)")
    s.add_argument("--contact-net", help="the frozen f_δ: training workdir or .msgpack (default: the bundled one)")
    s.add_argument("--config", choices=TRANSFER_CONFIGS, default="cpu")
    s.add_argument("--workdir", required=True)
    s.add_argument("--steps", type=int)
    s.add_argument("--learning-rate", type=float, help="peak learning rate (default: the configuration's)")
    s.add_argument("--warmup-steps", type=int, help="linear warm-up steps (default: the configuration's)")
    s.add_argument("--seed", type=int, help="data order and pairing seed (default: the configuration's)")
    s.add_argument("--checkpoint-every", type=int, help="steps between checkpoints (default: the configuration's)")
    s.add_argument("--loss-weight", action="append", default=[], metavar="NAME=VALUE",
                   help="override one of the loss's weights (cyc, style, tj, ctt, alpha_tj, hip_rec, path_unit_cm; foot, latent, "
                        "latent_self: terms the paper does not have, 0 there; style.LABEL: L_style's weight on the pairs "
                        "whose style motion has LABEL, 1 in the paper); repeatable; the paper's are the default")
    s.add_argument("--contents-from", metavar="PREFIX",
                   help="content windows from the training clips whose take starts with PREFIX, or 'all' (every "
                        "training clip, Bandai dataset 1's actions among them: a departure); default: the style "
                        "clips' (dataset-2), as the paper")
    s.add_argument("--init-from", metavar="W",
                   help="start from this trained generator (workdir or .msgpack) with a fresh optimiser and schedule")
    s.add_argument("--resume", action="store_true")
    s.add_argument("--distributed", action="store_true")
    s.set_defaults(func=_lazy("transfer", "cmd_train_transfer"))

    s = sub.add_parser("train-style-classifier", help="train the style classifier behind SA and style FMD")
    s.add_argument("--data", nargs="+", required=True)
    s.add_argument("--dataset", choices=DATASET_NAMES)
    s.add_argument("--config", choices=CLASSIFIER_CONFIGS, default="default")
    s.add_argument("--workdir", required=True)
    s.add_argument("--steps", type=int)
    s.add_argument("--checkpoint-every", type=int, help="steps between checkpoints (default: the configuration's)")
    s.add_argument("--resume", action="store_true")
    s.add_argument("--distributed", action="store_true")
    s.set_defaults(func=_lazy("transfer", "cmd_train_style_classifier"))

    s = sub.add_parser("transfer", help="style transfer with three dials: style, contact timing, trajectory")
    s.add_argument("--content", required=True, metavar="A.bvh", help="the motion to restyle")
    s.add_argument("--style", required=True, metavar="B.bvh", help="the motion whose style is taken")
    s.add_argument("--contact", metavar="C.bvh", help="the motion whose contact timing --contact-weight dials in "
                                                     "(default: the style motion)")
    s.add_argument("--trajectory", metavar="D.bvh", help="the motion whose trajectory --trajectory-weight dials in "
                                                        "(default: the style motion)")
    s.add_argument("--style-weight", type=float, default=1.0, metavar="W", help="0: the content's style, 1: the style motion's")
    s.add_argument("--contact-weight", type=float, default=0.0, metavar="W", help="0: the content's contact timing")
    s.add_argument("--trajectory-weight", type=float, default=0.0, metavar="W", help="0: the content's trajectory")
    s.add_argument("--checkpoint", help="generator training workdir or .msgpack (default: the bundled model)")
    add_rule_flags(s, RUN_RULES["transfer"], paper=GENERATOR_PAPER)
    s.add_argument("--lock-feet", action="store_true", help="lock the feet by IK on the contacts the output's hip gives "
                   "through f_δ (a post-process the paper compares against, not its method)")
    s.add_argument("--realise-contacts", action="store_true", help="with --contact-weight 1: solve the written feet for the "
                   "contact motion's own footfalls, frame by frame (the edit's feet objective; a departure; the contact "
                   "motion must be at least as long as the content)")
    s.add_argument("--json", action="store_true", help="keys: output, frames, joints, left_stance, right_stance, the weights, "
                   f"{rule_keys()}, feet_locked")
    s.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    add_skeleton_flags(s)
    s.set_defaults(func=_lazy("transfer", "cmd_transfer"))

    s = sub.add_parser("eval-transfer", help="the paper's style, contact and trajectory experiments and the z-swap baseline")
    s.add_argument("--checkpoint", help="generator training workdir or .msgpack (default: the bundled model)")
    s.add_argument("--classifier", help="style classifier workdir or .msgpack (default: the bundled one)")
    s.add_argument("--data", nargs="+", required=True)
    s.add_argument("--dataset", choices=DATASET_NAMES)
    s.add_argument("--split", choices=("test", "val", "train"), default="test")
    s.add_argument("--pairs", type=int, default=256)
    s.add_argument("--seed", type=int, default=0)
    add_rule_flags(s, RUN_RULES["transfer"], paper=GENERATOR_PAPER)
    s.add_argument("--lock-feet", choices=("fdelta", "content", "self", "fdelta|self"), help="lock the outputs' feet by IK on f_δ(H) of the output "
                   "(fdelta), on the content's contacts (content), on the unlocked animation's own labels (self) or on either of "
                   "f_δ(H) and those (fdelta|self): the post-process of the paper's Table 4, not its method")
    s.add_argument("--json", action="store_true", help='keys: "style", "contact", "trajectory" (each by factor "0.5", "1.0"), '
                                                         f'"zswap", "pairs", {rule_keys()}')
    s.set_defaults(func=_lazy("transfer", "cmd_eval_transfer"))

    s = sub.add_parser("eval-manifold", help="sample from the manifold along held-out hips and score it")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled manifold)")
    s.add_argument("--data", nargs="+", required=True)
    s.add_argument("--dataset", choices=DATASET_NAMES)
    s.add_argument("--split", choices=("all", "train", "test"), default="all")
    s.add_argument("--samples", type=int, default=20)
    add_rule_flags(s, RUN_RULES["manifold"])
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_lazy("models", "cmd_eval_manifold"))

    s = sub.add_parser("sample", help="N motions that follow the hip of FILE")
    s.add_argument("--hip-from", required=True, metavar="FILE")
    s.add_argument("-n", type=int, default=5)
    s.add_argument("--out", required=True, metavar="DIR", help="folder for the BVH files (created if absent)")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled manifold)")
    s.add_argument("--seed", type=int, default=0)
    add_rule_flags(s, RUN_RULES["manifold"])
    add_skeleton_flags(s)
    s.set_defaults(func=_lazy("models", "cmd_sample"))

    s = sub.add_parser("project", help="project a motion onto the manifold (clean-up)")
    s.add_argument("file")
    s.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled manifold)")
    add_rule_flags(s, RUN_RULES["manifold"])
    s.add_argument("--speed", type=float, default=1.0, metavar="S", help="scale the hip's ground speed by S (turns kept)")
    s.add_argument("--hip-from", metavar="OTHER.bvh", help="decode along another motion's hip signal")
    s.add_argument("--stance", metavar="fit|SHARE", help="ask the written feet for a stance share: fit, the share real "
                   "walks have at the new speed (the training walks' fit), or a number in (0, 1); a feet solve, a "
                   "departure (default: the paper's, the manifold decodes the legs)")
    s.add_argument("--json", action="store_true", help="print the result as one line of JSON")
    add_skeleton_flags(s)
    s.set_defaults(func=_lazy("models", "cmd_project"))

    s = sub.add_parser("edit-contacts", help="new footsteps without a reference motion (Eq. 6 through f_δ)")
    s.add_argument("file")
    what = s.add_mutually_exclusive_group(required=True)
    what.add_argument("--contacts", metavar="PATTERN.json", help="the target pattern (keys of `contacts --json`)")
    what.add_argument("--switch-legs", action="store_true", help="the clip's contacts with the legs switched")
    what.add_argument("--add-steps", type=int, metavar="N", help="split the N longest stances with a swing (1 to 3)")
    what.add_argument("--remove-steps", type=int, metavar="N", help="fill N swings with stance, nearest the middle first "
                      "(1 to 3; the foot stays planted, so the walk slows down)")
    what.add_argument("--shift", type=int, metavar="FRAMES", help="the clip's contacts FRAMES later (earlier if negative)")
    s.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    s.add_argument("--lam", type=float, default=EDIT_LAM, help=f"weight of the path term (λ, default {EDIT_LAM:g})")
    s.add_argument("--sigma", type=float, default=EDIT_SIGMA,
                   help=f"weight of the hip-change term (σ, default {EDIT_SIGMA:g}; per std of the hip when smoothing)")
    s.add_argument("--smoothing", type=float, default=EDIT_SMOOTHING, metavar="FRAMES",
                   help="search smooth hip changes (Gaussian of this many frames; 0: the paper's per-frame ĥ)")
    s.add_argument("--start", choices=EDIT_STARTS, default=EDIT_STARTS[0],
                   help="shift: from the input hip shifted in time to the pattern's gait phase (default); "
                        "input: from the input hip (the paper's; with --smoothing 0 the paper's whole problem)")
    s.add_argument("--solver", choices=("lm", "gauss-newton", "bfgs", "adam"), default="lm")
    s.add_argument("--max-steps", type=int, default=EDIT_MAX_STEPS)
    s.add_argument("--objective", choices=EDIT_OBJECTIVES, default=EDIT_OBJECTIVES[0],
                   help="fdelta: the paper's Eq. 6, f_δ of the edited hip asked for the pattern; feet: Eq. 6, then the "
                        "written animation's own soft contact labels asked for it, over the hip and the latents "
                        "(a departure)")
    s.add_argument("--feet-steps", type=int, metavar="N", help="Adam steps of --objective feet (default: the library's)")
    s.add_argument("--feet-lam", type=float, metavar="L", help="the path's weight in --objective feet (default: the library's)")
    s.add_argument("--feet-stance", choices=EDIT_FEET_STANCES, help="the stance frames' term of --objective feet: log, "
                   "-log of the soft label (default); squared, (1 - label)^2, as before 2026-12-24 (saturates where the "
                   "foot slides fast)")
    s.add_argument("--feet-path", choices=EDIT_FEET_PATHS, help="the path --objective feet keeps: hip, the integrated "
                   "hip on the input's (default; the written root strays several cm); written, the written root's "
                   "ground path on the input's (within 1.3 cm on validation walks, the feet skating more)")
    s.add_argument("--feet-floor", choices=EDIT_FEET_FLOORS, help="what --objective feet measures the feet's height "
                   "from: own, each foot joint's lowest height in the decoded animation (the solve can lower it by "
                   "pushing a foot through the floor); kept, the input's rest heights, fixed, a foot below them or a "
                   "stance foot above them penalised (default: the library's)")
    s.add_argument("--feet-swing", choices=EDIT_FEET_SWINGS, help="the swing frames' term of --objective feet: "
                   "squared, (ankle or toe low)^2 (nearly flat where the foot is planted); log, -log(ankle and toe "
                   "lifted) (default: the library's)")
    s.add_argument("--feet-frames", choices=EDIT_FEET_FRAMES, help="the frames --objective feet asks for the pattern: "
                   "events, those within 15 frames of a requested event; all, every frame; stances, every stance frame and the "
                   "swing frames near a requested event (default: the library's)")
    s.add_argument("--feet-swing-weight", type=float, metavar="W", help="the weight of --objective feet's swing "
                   "term near the requested events, against its stance term (default: the library's)")
    s.add_argument("--feet-other-swings", type=float, metavar="W", help="with --feet-frames all, the swing term's "
                   "weight on the walk's swings no requested event is near (default: the library's)")
    s.add_argument("--feet-mu", type=float, metavar="MU", help="the weight of the feet's slide (Fv-weighted foot steps "
                   "over every frame) in --objective feet (default: the library's)")
    s.add_argument("--feet-settings", choices=EDIT_FEET_SETTINGS, default=EDIT_FEET_SETTINGS[0],
                   help="where the --feet-* options left out come from: by-edit, the added-steps settings (kept floor, "
                        "log terms, the written path, every frame, swing weight 10 near the events, 0.1 elsewhere) where "
                        "the pattern only adds steps, elsewhere the library's defaults with the input's floor kept "
                        "(and the written path and the log swing term, unless the walk pauses for a removed step) "
                        "(the default); default, the library's defaults for every pattern")
    s.add_argument("--feet-stop", action=argparse.BooleanOptionalAction, default=None,
                   help="stop the feet solve once the edit holds in the written animation (every requested event in its "
                        "labels and from the input's floor, every asked swing lifting the foot, no foot sunk more "
                        "than 1 cm below the input's floor) with its feet skating at most 1.3x the input's, judged "
                        "every 40 steps (default: the library's)")
    s.add_argument("--lock-feet", action="store_true", help="plant the written feet by IK on their own stance frames "
                   "(as lock-feet) before the edit is judged (a post-process, not the paper's method)")
    s.add_argument("--checkpoint", help="manifold workdir or .msgpack (default: the bundled manifold)")
    s.add_argument("--contact-checkpoint", help="f_δ workdir or .msgpack (default: the bundled f_δ)")
    add_rule_flags(s, RUN_RULES["manifold"])
    s.add_argument("--json", action="store_true", help="keys: realised, events, requested_events, realised_events, "
                   "events_requested, events_realised, tolerance, label_precision, label_recall, target_precision, "
                   "target_recall, path_mean_cm, path_max_cm, route_max_cm, time_lost_s, baselines, solver, seconds, output")
    add_skeleton_flags(s)
    s.set_defaults(func=_lazy("models", "cmd_edit_contacts"))

    s = sub.add_parser("export-torch", help="f_δ or the manifold's decoder as a file plain torch loads (TorchScript or torch.export)")
    s.add_argument("model", choices=("fdelta", "manifold"))
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled model)")
    s.add_argument("--state-dict", metavar="SD.pt", help="also write the torch twin's state dict here")
    s.add_argument("-o", "--output", required=True, metavar="FILE.{pt,pt2}",
                   help=".pt: TorchScript (torch.jit.load); .pt2: a torch.export program (torch.export.load), batch and "
                        "frames dynamic")
    s.set_defaults(func=_lazy("torch_cli", "cmd_export_torch"))

    s = sub.add_parser("import-torch", help="a torch twin's state dict back into a bundled .msgpack model")
    s.add_argument("state_dict", metavar="STATE_DICT.pt")
    s.add_argument("--model", choices=("fdelta", "manifold"), default="manifold")
    s.add_argument("--config", help="the network's configuration (default: that of --like)")
    s.add_argument("--variant", choices=VARIANTS, default="sequence", help="manifold variant, with --config")
    s.add_argument("--like", help="the model whose statistics and skeleton it takes (default: the bundled one)")
    s.add_argument("-o", "--output", required=True, metavar="OUT.msgpack")
    s.set_defaults(func=_lazy("torch_cli", "cmd_import_torch"))

    s = sub.add_parser("export", help="write a training workdir's model as a bundled .msgpack with its model card")
    s.add_argument("model", choices=("fdelta", "manifold", "transfer", "style-classifier"))
    s.add_argument("--checkpoint", required=True, metavar="W", help="the training workdir")
    s.add_argument("-o", "--output", required=True, metavar="OUT.msgpack", help="also writes OUT.json beside it")
    s.add_argument("--step", type=int, help="manifold: a kept checkpoint's step (default: the latest)")
    add_rule_flags(s, dict.fromkeys(n for names in EXPORT_RULES.values() for n in names), paper=None,
                   prefix=f"the rule the exported file carries, the card's held-out numbers measured by it "
                          f"({rules_by_model(EXPORT_RULES)}): ")
    s.add_argument("--manifold", metavar="FILE.msgpack",
                   help="transfer: a manifold file beside OUT, exported from the manifold workdir the generator was "
                        "trained with, to name instead of writing a copy (its weights must be that manifold's)")
    s.add_argument("--card", metavar="CARD.json",
                   help="model card merged into the metadata (data, licence, command, held-out numbers)")
    s.set_defaults(func=_lazy("models", "cmd_export"))

    s = sub.add_parser("reproduce", help="the paper's tables with ours beside them (Markdown and JSON)")
    s.add_argument("--from-results", action="store_true",
                   help="rebuild the tables from the committed result files alone (no evaluation; under a second); "
                        "without it the bundled models' evaluations are re-run first (minutes) and their rows taken "
                        "from the re-run")
    s.add_argument("--data", nargs="+", metavar="DIR", help="without --from-results: the Bandai-Namco folders to "
                                                            "evaluate on (default ../shared/mocap/bandai-namco-1 and -2)")
    s.add_argument("--only", nargs="+", choices=tuple(RERUN), default=list(RERUN),
                   help="without --from-results: re-run these evaluations (default all: f_δ, the manifold, the "
                        "generator, the manifold's capability rows of Main Tab. 5)")
    s.add_argument("--train", action="store_true",
                   help="re-train the four models first, into -o DIR/train (the package untouched; resumable: the same "
                        "command continues a stopped run), then re-run the evaluations with them. Needs a source "
                        "checkout (experiments/train_defaults.py) and the shared Bandai-Namco folders; cpu: hours on a "
                        "2-core CPU, the generator's seven runs alone 118 min)")
    s.add_argument("--config", choices=("cpu", "paper", "tiny"), default="cpu",
                   help="with --train: the bundled models' recipe (cpu, default), the paper-size networks (paper: "
                        "100,000 steps each for the manifold and the generator; days on a CPU, hours on one GPU by "
                        "estimate) or the same commands at a few steps each (tiny: minutes, to check the recipe runs)")
    s.add_argument("--pairs", type=int, default=256, help="test pairs for the generator's evaluations (default 256, "
                                                         "as the committed numbers)")
    s.add_argument("--samples", type=int, default=20, help="prior samples per held-out hip for the manifold's (default 20)")
    s.add_argument("--results", metavar="DIR", help="the results folder (default: experiments/results of the source "
                                                    "checkout the package runs from)")
    s.add_argument("-o", "--output", default="reproduce", metavar="DIR",
                   help="folder for tables.md and tables.json (created if its parent exists; default ./reproduce)")
    s.set_defaults(func=_lazy("reproduce", "cmd_reproduce"))
    return p


def main(argv=None) -> int:
    """Run the command line (``argv`` defaults to ``sys.argv[1:]``); returns the exit status: 0; 1 for bad
    input (files, skeletons, checkpoints: anything the arguments point to); 2 for bad arguments (argparse's
    own errors too)."""
    args = build_parser().parse_args(argv)
    from ..io.bvh import BvhError

    try:
        if args.command not in ("info", "reproduce"):  # every command that compiles: reuse earlier compilations
            from .compile_cache import enable_compilation_cache

            enable_compilation_cache(not args.no_compile_cache)
        return args.func(args)
    except BrokenPipeError:
        return 0
    except (BvhError, OSError, ValueError, KeyError, FloatingPointError) as e:
        from ..core.skeleton_map import SkeletonError
        from ..io.storage import ModelKindError

        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        if isinstance(e, OSError) and e.filename is not None:  # raised by the OS: the path and the reason, no Errno
            msg = f"{e.filename}: {(e.strerror or 'cannot be read').lower()}"
        print(f"jaxcontact: error: {msg}", file=sys.stderr)
        return 2 if isinstance(e, (UsageError, ModelKindError, SkeletonError)) else 1


if __name__ == "__main__":
    sys.exit(main())
