"""The motion commands (info, contacts, reconstruct, lock-feet): values against the library and the data."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import CLIPS

from jaxcontact import load_bvh


def test_info_cli_json():
    out = subprocess.run(
        [sys.executable, "-m", "jaxcontact", "info", "--json", str(CLIPS / "neutral_01_000.bvh.gz")],
        capture_output=True, text=True, check=True,
    )
    info = json.loads(out.stdout)
    assert info["frames"] == 327 and abs(info["fps"] - 120) < 0.01 and len(info["joints"]) == 31
    assert info["joints"][0] == {
        "name": "Hips", "parent": None, "channels": ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"],
        "rotation_order": "ZYX", "offset": info["joints"][0]["offset"],
    }


def test_info_cli_reports_errors(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n}\n"
                   "MOTION\nFrames: 2\nFrame Time: 0.0333333\n0 0 0\n0 zero 0\n")
    out = subprocess.run([sys.executable, "-m", "jaxcontact", "info", str(bad)], capture_output=True, text=True)
    assert out.returncode == 1  # bad input (usage errors exit 2)
    assert f"{bad}, line 11" in out.stderr and "zero" in out.stderr and "Traceback" not in out.stderr and out.stdout == ""


def test_contacts_json_is_the_library_labels(tmp_path, capsys):
    from jaxcontact.cli import main
    from jaxcontact.representation.clip import encode_motion

    f = CLIPS / "Neutral_FW_first300.bvh.gz"
    assert main(["contacts", str(f), "--json", "--plot", str(tmp_path / "c.png")]) == 0
    d = json.loads(capsys.readouterr().out)
    labels = encode_motion(load_bvh(f)).contacts.astype(int)
    assert set(d) == {"fps", "left", "right"} and d["fps"] == 30.0
    assert d["left"] == labels[:, 0].tolist() and d["right"] == labels[:, 1].tolist()
    assert 0.3 < np.mean(d["left"]) < 0.8 and (tmp_path / "c.png").stat().st_size > 10000
    assert main(["contacts", str(f)]) == 0  # the text form: one line per leg, '#' for contact
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split()[-1] == "".join("#" if v else "." for v in labels[:, 0])


@pytest.mark.parametrize("mode", ["rotation", "position", "velocity"])
def test_reconstruct_writes_the_decoded_clip_and_reports_its_error(mode, tmp_path, capsys):
    from helpers import reference_30fps_cm

    from jaxcontact.cli import main

    f = CLIPS / "dataset-1_walk_normal_001.bvh.gz"
    out = tmp_path / "r.bvh"
    assert main(["reconstruct", str(f), "--mode", mode, "-o", str(out)]) == 0
    text = capsys.readouterr().out
    m = re.search(r"error mean ([0-9.]+) cm, max ([0-9.]+) cm", text)
    assert m and f"{mode}-based" in text
    # the file against the independent reader's positions of the input, joint by joint, on the input's whole
    # skeleton (the static joint_Root above Hips written as the file has it)
    names, ref = reference_30fps_cm(f)
    back = load_bvh(out)
    assert back.skeleton.names == load_bvh(f).skeleton.names and back.skeleton.names[0] == "joint_Root"
    err = np.linalg.norm(back.global_positions() - ref[:, [names.index(n) for n in back.skeleton.names]], axis=-1)
    assert err.max() < 2e-3
    assert abs(float(m.group(1)) - err.mean()) < 1e-4 and abs(float(m.group(2)) - err.max()) < 1e-4


@pytest.mark.parametrize("name", ["dataset-2_walk_normal_001.bvh.gz", "angry_13_000.bvh.gz", "Neutral_FW_first300.bvh.gz"])
def test_lock_feet_plants_the_feet_and_leaves_the_rest(name, tmp_path, capsys):
    """``lock-feet`` on each skeleton (Bandai, CMU, 100STYLE): 30 fps on the file's whole skeleton, every
    joint but the legs' where the independent reader puts it, the toes (the held joints) moving less over the
    ground inside each labelled contact at the file's own heights, and the reported Fv lower after than
    before."""
    from helpers import reference_30fps_cm

    from jaxcontact.cli import main
    from jaxcontact.representation.clip import encode_motion

    f = CLIPS / name
    out = tmp_path / "l.bvh"
    assert main(["lock-feet", str(f), "-o", str(out), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    clip = encode_motion(load_bvh(f))
    back = load_bvh(out)
    assert back.skeleton.names == load_bvh(f).skeleton.names and abs(back.fps - 30.0) < 1e-3
    assert r["frames"] == back.num_frames == clip.num_frames and r["contacts"] == "labels"
    names, ref = reference_30fps_cm(f)
    got = back.global_positions() * clip.profile.scale
    ref = ref[:, [names.index(n) for n in back.skeleton.names]]
    feet = clip.profile.foot_indices(back.skeleton)
    par = back.skeleton.parents
    legs = {j for a in feet[0::2] for j in (par[a], a)} | set(feet[1::2])  # knees, ankles, toes (and below)
    legs |= {j for j in range(len(names)) if any(p in legs for p in _ancestors(par, j))}
    rest = [j for j in range(len(back.skeleton.names)) if j not in legs]
    assert np.linalg.norm(got[:, rest] - ref[:, rest], axis=-1).max() < 2e-3
    for leg, toe in enumerate(feet[1::2]):
        held = clip.contacts[1:, leg] & clip.contacts[:-1, leg]
        step = lambda g: np.linalg.norm(np.diff(g[:, toe, [0, 2]], axis=0), axis=-1)[held]  # noqa: E731
        # (not to 0: a hold out of the leg's reach slides with the animation; the 100STYLE walk keeps 65 %)
        assert held.sum() >= 5 and step(got).mean() < 0.7 * step(ref).mean(), (leg, step(got).mean(), step(ref).mean())
    np.testing.assert_allclose(got[:, list(feet), 1], ref[:, list(feet), 1], atol=2e-3)  # no foot lifted
    assert r["foot_skating_after"] < r["foot_skating_before"]


def _ancestors(parents, j):
    out = []
    while parents[j] >= 0:
        j = parents[j]
        out.append(j)
    return out


def test_lock_feet_refuses_bad_settings_and_writes_nothing(tmp_path, capsys):
    from jaxcontact.cli import main

    out = tmp_path / "l.bvh"
    assert main(["lock-feet", str(CLIPS / "angry_13_000.bvh.gz"), "-o", str(out), "--leash", "0"]) == 2
    assert "--half-life must be >= 0 and --leash positive, got 4 and 0" in capsys.readouterr().err and not out.exists()
    assert main(["lock-feet", str(CLIPS / "angry_13_000.bvh.gz"), "-o", str(out), "--half-life", "-1"]) == 2
    assert "--half-life must be >= 0 and --leash positive, got -1 and 5" in capsys.readouterr().err and not out.exists()
