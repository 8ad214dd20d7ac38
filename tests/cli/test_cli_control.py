"""The hip-control commands: edit-contacts reports its solve honestly (a solve cut short says so and exits 1),
project follows a scaled or borrowed hip, and bad patterns or values are refused."""

import json

import numpy as np
import pytest
from helpers import CLIPS

from jaxcontact import load_bvh, save_bvh
from jaxcontact.cli import main


@pytest.fixture(scope="module")
def short_walk(tmp_path_factory):
    """The first 96 frames (3.2 s at 30 fps) of a bundled Bandai walk."""
    m = load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    path = tmp_path_factory.mktemp("w") / "walk96.bvh"
    save_bvh(path, m.replace(rotations=m.rotations[:96], translations=m.translations[:96]))
    return path


def test_edit_contacts_reports_a_solve_cut_short(short_walk, tmp_path, capsys):
    out = tmp_path / "e.bvh"
    rc = main(["edit-contacts", str(short_walk), "--switch-legs", "--max-steps", "3", "-o", str(out), "--json"])
    captured = capsys.readouterr()
    r = json.loads(captured.out)
    assert rc == 1 and "did not converge (nonlinear_max_steps_reached)" in captured.err
    assert r["status"] == "not converged: nonlinear_max_steps_reached" and r["steps"] == 3
    assert r["loss_after"] < r["loss_before"] and 0 <= r["agreement"] <= 1
    assert {"target_precision", "target_recall", "label_precision", "label_recall", "xz_cm", "seconds", "reached"} <= set(r)
    assert load_bvh(out).num_frames == 96  # the last iterate is written, and said to be one


def test_edit_contacts_refuses_a_bad_pattern(short_walk, tmp_path, capsys):
    (tmp_path / "p.json").write_text(json.dumps({"fps": 30.0, "left": [1] * 95, "right": [0] * 95}))
    rc = main(["edit-contacts", str(short_walk), "--contacts", str(tmp_path / "p.json"), "-o", str(tmp_path / "e.bvh")])
    assert rc == 1 and "95 frames, but the clip has 96" in capsys.readouterr().err
    assert not (tmp_path / "e.bvh").exists()
    assert main(["edit-contacts", str(short_walk), "--add-steps", "0", "-o", str(tmp_path / "e.bvh")]) == 2
    assert main(["edit-contacts", str(short_walk), "--switch-legs", "--smoothing", "0", "-o", str(tmp_path / "e.bvh")]) == 2
    assert "--start input" in capsys.readouterr().err and not (tmp_path / "e.bvh").exists()


def test_project_with_a_scaled_or_borrowed_hip(short_walk, tmp_path, capsys):
    def travelled(path):
        root = load_bvh(path).global_positions()[:, 1]  # Hips (joint_Root, static, is joint 0)
        return float(np.linalg.norm(np.diff(root[:, [0, 2]], axis=0), axis=-1).sum())

    assert main(["project", str(short_walk), "-o", str(tmp_path / "a.bvh")]) == 0
    assert main(["project", str(short_walk), "-o", str(tmp_path / "b.bvh"), "--speed", "1.5"]) == 0
    ratio = travelled(tmp_path / "b.bvh") / travelled(tmp_path / "a.bvh")
    assert 1.5 * 0.85 < ratio < 1.5 * 1.15, ratio
    assert main(["project", str(short_walk), "-o", str(tmp_path / "c.bvh"), "--speed", "0"]) == 2
    long = str(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    assert main(["project", str(short_walk), "-o", str(tmp_path / "d.bvh"), "--hip-from", long]) == 0
    assert load_bvh(tmp_path / "d.bvh").num_frames == 96
    capsys.readouterr()
    assert main(["project", long, "-o", str(tmp_path / "e.bvh"), "--hip-from", str(short_walk)]) == 1
    assert "fewer than the clip's" in capsys.readouterr().err and not (tmp_path / "e.bvh").exists()
