"""What the style-transfer studies share: the Bandai-Namco dataset, the generator and classifier of a run
(its workdir or the bundled file) with the dials and drift gain a command line names, and the file-name
suffixes that keep each variant's numbers in its own file. Run through ``python experiments/transfer.py``."""

from pathlib import Path

from common import bandai_folders, workdir_or_bundled

from jaxcontact import datasets as D


def dataset(window: int = 64):
    """The Bandai-Namco windows at ``window`` frames (the generator's manifold's; the bundled one's is 64)."""
    return D.build_dataset(bandai_folders(), D.DatasetConfig(window=window))


def load_models(run, classifier="default", manifold=None, drift_gain=None, args=None):
    """The generator and classifier of those runs (their workdirs, or the bundled files exported from them);
    ``manifold``: decode through this manifold (a workdir or a file) instead of the one the generator was
    trained with; ``drift_gain``: reconstruct at this gain (None: the manifold's own); ``args``: a command
    line whose ``--trajectory-dial``, ``--contact-dial``, ``--style-dial``, ``--slow-frames``, ``--content-detail`` and ``--detail-legs`` set the generator's rules (the
    paper's ``code`` unless it names a departure, whether the generator comes from its workdir or
    from the bundled file, which carries the departures: the same command gives the same numbers either way)."""
    from jaxcontact.classifier import DEFAULT_CLASSIFIER
    from jaxcontact.classifier import load as load_clf
    from jaxcontact.manifold import load as load_manifold
    from jaxcontact.transfer import DEFAULT_TRANSFER, load

    m = None if manifold is None else load_manifold(manifold)
    model = load(workdir_or_bundled("transfer", run, DEFAULT_TRANSFER), manifold=m)
    model = model.with_rules(model.rules.replace(drift_gain=drift_gain))
    if args is not None:
        model = model.with_dials(getattr(args, "trajectory_dial", None) or "code", getattr(args, "contact_dial", None) or "code",
                                 getattr(args, "slow_frames", None) or 31, getattr(args, "style_dial", None) or "code")
        model = model.with_rules(model.rules.replace(content_detail=getattr(args, "content_detail", None) or 0.0,
                                                     detail_legs=getattr(args, "detail_legs", None) or "all"))
    return model, load_clf(workdir_or_bundled("classifier", classifier, DEFAULT_CLASSIFIER))


def manifold_tag(path) -> str:
    """A manifold's name in file names: a file's stem, a workdir's whole name (which may hold a dot, as in
    ``sequence-cpu-prior-rows-0.25``)."""
    p = Path(path)
    return p.stem if p.suffix == ".msgpack" else p.name


def variant(args) -> tuple[str, str]:
    """(command-line flags, file-name suffix) of the options that change what an evaluation measures."""
    flags, suffix = "", ""
    if getattr(args, "drift_gain", None) is not None:
        flags, suffix = flags + f" --drift-gain {args.drift_gain:g}", suffix + f"_k{args.drift_gain:g}"
    if getattr(args, "manifold", None) is not None:
        flags, suffix = flags + f" --manifold {args.manifold}", suffix + f"_manifold-{manifold_tag(args.manifold)}"
    if getattr(args, "project", False):
        flags, suffix = flags + " --project", suffix + "_projected"
    if getattr(args, "lock_feet", None) is not None:
        flags, suffix = flags + f" --lock-feet {args.lock_feet}", suffix + f"_locked-{args.lock_feet.replace('|', '-or-')}"
    # the dials: files without their suffix are of the paper's rules ("code"), as every file written before the
    # departures existed is
    frames = getattr(args, "slow_frames", None) or 31
    n = "" if frames == 31 else str(frames)
    departed = False
    for which, tag in (("trajectory", "tj"), ("contact", "ct"), ("style", "st")):
        dial = getattr(args, f"{which}_dial", None) or "code"
        if dial != "code":
            flags, suffix, departed = flags + f" --{which}-dial {dial}", suffix + f"_{tag}-{dial}{n}", True
    if n and departed:
        flags += f" --slow-frames {frames}"
    if getattr(args, "content_detail", None):
        flags, suffix = flags + f" --content-detail {args.content_detail:g}", suffix + f"_cd{args.content_detail:g}"
    if getattr(args, "detail_legs", None) not in (None, "all"):
        flags, suffix = flags + f" --detail-legs {args.detail_legs}", suffix + f"_legs-{args.detail_legs}"
    return flags, suffix


def pairs_suffix(args, compared_at=None) -> str:
    """The file-name part for a pair count other than the one every run is compared at (``compared_at``; by
    default 64 on val, 256 on test, as the evaluations are; the dials: 64 on both)."""
    usual = {"val": 64, "test": 256}[args.split] if compared_at is None else compared_at
    return "" if args.pairs == usual else f"_{args.pairs}"


def json_load(path):
    import json

    return json.loads(path.read_text())
