"""Where experiments read data and write results: one folder per study and run,
``experiments/results/<study>/<run>/``, and training workdirs under ``runs/<study>/<run>/`` (not committed).
``$JAXCONTACT_RESULTS`` and ``$JAXCONTACT_RUNS`` put them elsewhere (``jaxcontact reproduce --train`` re-trains
into its own folder so)."""

import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(os.environ.get("JAXCONTACT_RESULTS") or ROOT / "experiments" / "results")
RUNS = Path(os.environ.get("JAXCONTACT_RUNS") or ROOT / "runs")
LICENCE = "CC BY-NC 4.0 (trained on Bandai-Namco data)"
TRAINED_ON = "Bandai-Namco 1+2 training split"


def bandai_folders():
    """The two Bandai-Namco folders of the shared motion capture (exits with a message when absent)."""
    from jaxcontact import datasets as D

    mocap = D.mocap_dir()
    data = [mocap / "bandai-namco-1", mocap / "bandai-namco-2"]
    if not all(d.is_dir() for d in data):
        sys.exit(f"shared motion capture not found at {mocap} (set JAXCONTACT_MOCAP)")
    return data


def generator(path=None):
    """The bundled generator, or the one at ``path`` (a training workdir or an exported ``.msgpack``) run by the
    bundled generator's rules, so that a candidate and the bundled model are compared on the same rules."""
    import jaxcontact as jc
    from jaxcontact.pipeline import model_rules

    bundled = jc.load_transfer()
    return bundled if path is None else jc.load_transfer(path).with_rules(model_rules(bundled))


def clip_skating(clip) -> float:
    """Fv of a clip's feet (cm a frame) on the floor its encoding found (``jaxcontact.metrics.clip_foot_skating``)."""
    from jaxcontact.metrics import clip_foot_skating

    return clip_foot_skating(clip)


def run_dir(study: str, run: str) -> Path:
    """``experiments/results/<study>/<run>/`` (created), or ``<study>/attempts/<run>/`` for a run archived there
    (a recipe tried and not shipped)."""
    archived = RESULTS / study / "attempts" / run
    if archived.is_dir():
        return archived
    d = RESULTS / study / run
    d.mkdir(parents=True, exist_ok=True)
    return d


def workdir(study: str, run: str) -> Path:
    return RUNS / study / run


def bundled_run(bundle: Path) -> str | None:
    """The name of the training workdir a bundled model was exported from, read off its card: the ``--run`` of
    the command that evaluated it (a generator), else the ``--workdir`` of the command that trained it."""
    import re

    info = json.loads(Path(bundle).with_suffix(".json").read_text()).get("info", {})
    found = re.search(r"--run (\S+)", info.get("evaluated_by", "")) or re.search(r"--workdir runs/\w+/(\S+)$",
                                                                                 info.get("command", ""))
    return found.group(1) if found else None


def workdir_or_bundled(study: str, run: str, bundle: Path) -> Path:
    """``runs/<study>/<run>``, or, where that workdir is not on this machine, the bundled file exported from
    it (float32: the same parameters)."""
    work = RUNS / study / run
    if work.is_dir():
        return work
    if bundled_run(bundle) == run:
        return Path(bundle)
    raise FileNotFoundError(f"{work}: no such run here, and {Path(bundle).name} was not exported from it")


def record_run(study: str, run: str, **fields) -> None:
    """Merge ``fields`` into ``<run>/run.json`` (recipe, steps, status, command, headline numbers) that
    ``experiments/index.py`` lists."""
    path = run_dir(study, run) / "run.json"
    rec = json.loads(path.read_text()) if path.exists() else {"study": study, "run": run}
    rec.update(fields)
    path.write_text(json.dumps(rec, indent=2) + "\n")


def write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, indent=2) + "\n")


def selection_card(sel: dict) -> dict:
    """The model card's fields from a drift-gain selection (experiments/manifold_select.py): the test numbers
    at the chosen gain and how it was chosen."""
    return {"held_out": sel["test"],  # scored once at the chosen gain
            "drift_gain_selection": {
                "command": sel["command"], "rule": sel["rule"], "chosen": sel["chosen_drift_gain"],
                "val": [{k: r[k] for k in ("drift_gain", "contact_precision", "contact_recall", "foot_skating",
                                           "foot_skating_data")} for r in sel["val"]]}}
