"""The experiments index (experiments/README.md) is what ``python experiments/index.py`` makes of the run
folders as committed: a run's status, recipe or numbers changed without rebuilding the index fails here."""

import subprocess
import sys

from helpers import ROOT


def test_the_experiments_index_is_up_to_date(tmp_path):
    script = ROOT / "experiments" / "index.py"
    out = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    # and the check can fail: a copy of the project's experiments folder with one run's status changed
    import shutil

    copy = tmp_path / "p"
    shutil.copytree(ROOT / "experiments", copy / "experiments", ignore=shutil.ignore_patterns("__pycache__"))
    run = sorted((copy / "experiments" / "results" / "fdelta").glob("*/run.json"))[0]
    run.write_text(run.read_text().replace('"status": "', '"status": "x', 1))
    out = subprocess.run([sys.executable, str(copy / "experiments" / "index.py"), "--check"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 1 and "out of date" in out.stderr
