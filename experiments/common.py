"""Where experiments read data and write results: one folder per study and run,
``experiments/results/<study>/<run>/``, and training workdirs under ``runs/<study>/<run>/`` (not committed)."""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "experiments" / "results"
RUNS = ROOT / "runs"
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


def run_dir(study: str, run: str) -> Path:
    """``experiments/results/<study>/<run>/`` (created)."""
    d = RESULTS / study / run
    d.mkdir(parents=True, exist_ok=True)
    return d


def workdir(study: str, run: str) -> Path:
    return RUNS / study / run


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
