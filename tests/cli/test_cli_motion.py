"""The motion commands (info, contacts, reconstruct): values against the library and the data."""

import json
import subprocess
import sys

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


def test_cli_contacts_and_reconstruct(tmp_path):
    f = CLIPS / "Neutral_FW_first300.bvh.gz"
    out = subprocess.run([sys.executable, "-m", "jaxcontact", "contacts", str(f), "--json", "--plot", str(tmp_path / "c.png")],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert set(d) == {"fps", "left", "right"} and d["fps"] == 30.0 and len(d["left"]) == 150
    assert set(d["left"]) <= {0, 1} and (tmp_path / "c.png").stat().st_size > 10000
    out = subprocess.run([sys.executable, "-m", "jaxcontact", "reconstruct", str(f), "--mode", "position", "-o",
                          str(tmp_path / "r.bvh")], capture_output=True, text=True, check=True)
    assert "mean" in out.stdout and load_bvh(tmp_path / "r.bvh").num_frames == 150
