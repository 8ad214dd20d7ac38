"""Every command on bad input: a one-line error naming what is wrong, exit status 1 (input) or 2 (arguments),
and nothing written."""

import json
from pathlib import Path

import pytest
from helpers import CLIPS

import jaxcontact as jc
from jaxcontact.cli import main

WALK = str(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
BVH_COMMANDS = [  # commands that read one BVH file, with the arguments around it ({} is the file, {out} a file to write)
    ["info", "{}"],
    ["contacts", "{}", "--json"],
    ["contacts", "{}", "--predict"],
    ["reconstruct", "{}", "-o", "{out}"],
    ["project", "{}", "-o", "{out}"],
    ["sample", "--hip-from", "{}", "-n", "1", "--out", "{outdir}"],
]


def run(args, capsys):
    rc = main(args)
    err = capsys.readouterr().err.strip()
    return rc, err


def fill(cmd, f, tmp):
    return [a.format(f, out=str(tmp / "out.bvh"), outdir=str(tmp / "outdir")) for a in cmd]


@pytest.fixture
def bad_files(tmp_path):
    (tmp_path / "notbvh.bvh").write_text("hello, I am not a BVH file\n")
    (tmp_path / "odd.bvh").write_text(  # a valid file of a skeleton no profile knows
        "HIERARCHY\nROOT Body\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        "\tJOINT Arm\n\t{\n\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
        "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n"
        "0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n")
    return tmp_path


CASES = [(case, cmd) for case in ("missing", "not bvh", "unknown skeleton") for cmd in BVH_COMMANDS
         if not (case == "unknown skeleton" and cmd[0] == "info")]  # info describes any valid BVH file


@pytest.mark.parametrize("case,cmd", CASES, ids=lambda c: c if isinstance(c, str) else " ".join(c[:2]))
def test_bad_bvh_input(cmd, case, bad_files, capsys):
    f = {"missing": bad_files / "nope.bvh", "not bvh": bad_files / "notbvh.bvh", "unknown skeleton": bad_files / "odd.bvh"}[case]
    before = sorted(p.name for p in bad_files.iterdir())
    rc, err = run(fill(cmd, str(f), bad_files), capsys)
    assert rc == (2 if case == "unknown skeleton" else 1), (rc, err)  # legs that cannot be mapped: a usage error
    assert err.startswith("jaxcontact: error: ") and "\n" not in err and "Traceback" not in err
    expect = {"missing": "nope.bvh", "not bvh": "notbvh.bvh, line 1", "unknown skeleton": "odd.bvh"}[case]
    assert expect in err, err
    assert sorted(p.name for p in bad_files.iterdir()) == before  # nothing written


@pytest.mark.parametrize("cmd", [["reconstruct", WALK, "-o", "{out}"], ["project", WALK, "-o", "{out}"],
                                 ["edit-contacts", WALK, "--switch-legs", "-o", "{out}"],
                                 ["transfer", "--content", WALK, "--style", WALK, "-o", "{out}"],
                                 ["lock-feet", WALK, "-o", "{out}"]], ids=lambda c: c[0])
def test_bad_output_paths(cmd, tmp_path, capsys):
    (tmp_path / "afolder").mkdir()
    for out, expect in ((tmp_path / "afolder", "is a folder"), (tmp_path / "missing" / "x.bvh", "does not exist")):
        args = [a.replace("{out}", str(out)) for a in cmd]
        rc, err = run(args, capsys)
        assert rc == 2 and expect in err and "\n" not in err, err  # a bad argument, refused before any work
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afolder"] and not any((tmp_path / "afolder").iterdir())


def test_bad_checkpoints(tmp_path, capsys):
    (tmp_path / "empty").mkdir()  # no config.json
    fd = tmp_path / "fdelta_dir"
    (fd / "checkpoints").mkdir(parents=True)  # an f_δ workdir that never saved a checkpoint
    (fd / "config.json").write_text(json.dumps({"model": "contact_net", "model_config": {}, "hip_std": [1, 1, 1]}))
    (tmp_path / "lone.msgpack").write_bytes(b"\x80")  # parameters without their .json
    cases = [
        (["project", WALK, "-o", str(tmp_path / "o.bvh"), "--checkpoint", str(tmp_path / "empty")], 1, "no config.json"),
        (["project", WALK, "-o", str(tmp_path / "o.bvh"), "--checkpoint", str(fd)], 2,
         "holds a contact network f_δ, not a manifold"),
        (["transfer", "--content", WALK, "--style", WALK, "-o", str(tmp_path / "o.bvh"), "--checkpoint",
          str(Path(jc.__file__).parent / "data" / "models" / "manifold_bandai.msgpack")], 2,
         "manifold_bandai.msgpack holds a manifold, not a style-transfer generator"),
        (["contacts", WALK, "--predict", "--checkpoint", str(fd)], 1, "no checkpoint"),
        (["contacts", WALK, "--predict", "--checkpoint", str(tmp_path / "lone.msgpack")], 1, "lone.json"),
        (["project", WALK, "-o", str(tmp_path / "o.bvh"), "--checkpoint", str(tmp_path / "nothing")], 1, "no manifold here"),
        (["project", WALK, "-o", str(tmp_path / "o.bvh"), "--drift-gain", "2"], 2, "--drift-gain must be in [0, 1]"),
        (["sample", "--hip-from", WALK, "-n", "0", "--out", str(tmp_path / "s")], 2, "-n must be at least 1"),
        (["eval-transfer", "--data", str(CLIPS), "--drift-gain", "-0.1"], 2, "--drift-gain must be in [0, 1], got -0.1"),
        (["eval-transfer", "--data", str(CLIPS), "--pairs", "1"], 2, "--pairs must be at least 2"),
        (["export", "manifold", "--checkpoint", str(tmp_path / "empty"), "-o", str(tmp_path / "x.msgpack")], 1,
         "no config.json"),
    ]
    for args, code, expect in cases:
        rc, err = run(args, capsys)
        assert rc == code and expect in err and "\n" not in err, (args, rc, err)
    assert not (tmp_path / "o.bvh").exists() and not (tmp_path / "s").exists() and not (tmp_path / "x.msgpack").exists()


def test_bad_arguments_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["reconstruct", WALK, "--mode", "sideways", "-o", "x.bvh"])
    assert e.value.code == 2 and "invalid choice: 'sideways'" in capsys.readouterr().err


@pytest.mark.parametrize("args", [
    ["train-contact", "--checkpoint-every", "0"],
    ["train-contact", "--batch-size", "0"],
    ["train-manifold", "--config", "tiny", "--steps", "0"],
    ["train-manifold", "--config", "tiny", "--learning-rate", "-1"],
    ["train-style-classifier", "--config", "tiny", "--checkpoint-every", "0"],
    ["train-transfer", "--config", "tiny", "--warmup-steps", "-3"],
])
def test_training_commands_refuse_counts_and_rates_out_of_range(args, tmp_path, capsys):
    rc, err = run([*args, "--data", WALK, "--workdir", str(tmp_path / "w")], capsys)
    assert rc == 2 and err.startswith(f"jaxcontact: error: {args[0]}: TrainConfig.") and "got" in err, err
    assert len(err.splitlines()) == 1 and not (tmp_path / "w").exists()


def test_eval_manifold_refuses_zero_samples(tmp_path, capsys):
    rc, err = run(["eval-manifold", "--data", WALK, "--samples", "0", "--json"], capsys)
    assert rc == 2 and err == "jaxcontact: error: --samples must be at least 1, got 0", err


@pytest.mark.parametrize("flag", ["--window", "--stride"])
def test_dataset_refuses_a_window_or_stride_of_zero(flag, capsys):
    rc, err = run(["dataset", "--data", WALK, flag, "0"], capsys)
    assert rc == 2 and err.startswith(f"jaxcontact: error: dataset: DatasetConfig.{flag[2:]} must be a whole number"), err
