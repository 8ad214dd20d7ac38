"""The hip-control commands: edit-contacts reports its solve honestly (a solve cut short says so and exits 1),
project follows a scaled or borrowed hip, and bad patterns or values are refused."""

import json

import numpy as np
import pytest
from helpers import CLIPS

import jaxcontact as jc
from jaxcontact import load_bvh, save_bvh
from jaxcontact.cli import main


@pytest.fixture(scope="module")
def short_walk(tmp_path_factory):
    """The first 96 frames (3.2 s at 30 fps) of a bundled Bandai walk."""
    m = load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    path = tmp_path_factory.mktemp("w") / "walk96.bvh"
    save_bvh(path, m.replace(rotations=m.rotations[:96], translations=m.translations[:96]))
    return path


def test_edit_contacts_judges_each_requested_event_on_the_written_animation(short_walk, tmp_path, capsys):
    """Switching the legs of a walk, a solve cut short at 3 steps: the report lists every requested event with
    where the written animation has it, the verdict agrees with the labels of the file written (read back
    and labelled here), and the exit status follows the verdict, not the solver."""
    from jaxcontact.pipeline import judge_events
    from jaxcontact.representation.clip import encode_motion

    out = tmp_path / "e.bvh"
    rc = main(["edit-contacts", str(short_walk), "--switch-legs", "--max-steps", "3", "-o", str(out), "--json"])
    captured = capsys.readouterr()
    r = json.loads(captured.out)
    assert r["solver"]["status"] == "not converged: nonlinear max steps reached" and r["solver"]["steps"] == 3
    assert r["solver"]["loss_after"] < r["solver"]["loss_before"] and 0 <= r["solver"]["agreement"] <= 1
    assert {"target_precision", "label_precision", "label_recall", "path_mean_cm", "path_max_cm", "seconds",
            "baselines", "requested_events", "realised_events"} <= set(r)
    assert set(r["baselines"]) == {"no_edit", "shifted_start"} and r["baselines"]["no_edit"]["events_realised"] == 0
    written, before = encode_motion(load_bvh(out)), encode_motion(load_bvh(short_walk))
    assert written.num_frames == 96
    checks = judge_events(before.contacts, before.contacts[:, ::-1], written.contacts, r["tolerance"])
    assert len(r["requested_events"]) == len(checks) > 0
    assert [e["frame"] for e in r["realised_events"]] == [c.frame for c in checks if c.realised]
    assert r["realised"] == all(c.realised for c in checks)
    # the same events on the written feet measured from the input's rest heights (scipy's soft minimum, float64)
    from scipy.special import logsumexp

    from jaxcontact.representation.features import FLOOR_SOFTNESS

    feet = list(before.joint_index().feet)
    h_in = np.asarray(before.positions, np.float64)[:, feet, 1]
    rest = -FLOOR_SOFTNESS * (logsumexp(-h_in / FLOOR_SOFTNESS, axis=0) - np.log(len(h_in)))
    p = np.asarray(written.positions, np.float64)[:, feet]
    sq = np.sum(np.diff(p, axis=0, append=p[-1:] + (p[-1:] - p[-2:-1])) ** 2, axis=-1)  # the last step repeats
    joint = (sq < 1.0) & (p[..., 1] - rest < 5.0)
    held = np.stack([joint[:, 0] | joint[:, 1], joint[:, 2] | joint[:, 3]], axis=1)
    checks_held = judge_events(before.contacts, before.contacts[:, ::-1], held, r["tolerance"])
    assert r["events_on_input_rest"] == sum(c.realised for c in checks_held)
    assert r["realised_on_input_rest"] == all(c.realised for c in checks_held)
    # each asked swing (a target swing run starting at a requested lift-off or ending at a requested touch-down)
    # and whether the written foot's lower joint clears 5 cm above the input's rest there (numpy, float64)
    target = before.contacts[:, ::-1].astype(int)
    asked = []
    for leg in (0, 1):
        t = target[:, leg]
        edges = [0, *(np.flatnonzero(np.diff(t)) + 1), len(t)]
        for a, b in zip(edges[:-1], edges[1:]):
            lifts = [c for c in checks if c.leg == ("left", "right")[leg] and
                     ((c.kind == "lift-off" and abs(c.frame - a) <= r["tolerance"]) or
                      (c.kind == "touch-down" and abs(c.frame - b) <= r["tolerance"]))]
            if t[a] == 0 and lifts:
                above = p[a:b, 2 * leg : 2 * leg + 2, 1] - rest[2 * leg : 2 * leg + 2]  # ankle, toe
                asked.append((a, b, float(above.min(axis=1).max())))
    asked.sort()
    assert [(c["start"], c["stop"]) for c in r["swings"]] == [(a, b) for a, b, _ in asked] and asked
    np.testing.assert_allclose([c["peak_cm"] for c in r["swings"]], [pk for _, _, pk in asked], atol=0.02)
    assert [c["lifted"] for c in r["swings"]] == [pk > 5.0 for _, _, pk in asked]
    assert r["lifted"] == all(pk > 5.0 for _, _, pk in asked)
    # how far each written foot joint's rest height (the same soft minimum) fell below the input's, and which fell most
    drop = rest - (-FLOOR_SOFTNESS * (logsumexp(-p[..., 1] / FLOOR_SOFTNESS, axis=0) - np.log(len(p))))
    assert r["rest_drop_cm"] == pytest.approx(drop.max(), abs=0.02)
    assert r["sunk_joint"] == written.motion.skeleton.names[feet[int(np.argmax(drop))]]
    assert r["floor_kept"] == (drop.max() <= 1.0) and r["floor_sink_tolerance_cm"] == 1.0
    assert r["holds"] == (r["realised"] and r["realised_on_input_rest"] and r["lifted"] and r["floor_kept"])
    assert rc == (0 if r["holds"] else 1)
    if not r["realised"]:
        assert "not realised" in captured.err
    # the library's edit_motion returns the motion the command wrote, and the same verdict
    from jaxcontact import control
    from jaxcontact.pipeline import edit_motion

    motion, res = edit_motion(load_bvh(short_walk), control.switch_legs, max_steps=3, baselines=False)
    np.testing.assert_allclose(load_bvh(out).global_positions(), motion.global_positions(), atol=1e-2)
    assert res.realised == r["realised"] and res.to_dict()["requested_events"] == r["requested_events"]
    # --lock-feet: the library's lock_feet=True, reported, on the file written
    locked_out = tmp_path / "l.bvh"
    main(["edit-contacts", str(short_walk), "--switch-legs", "--max-steps", "3", "--lock-feet", "-o", str(locked_out),
          "--json"])
    r_locked = json.loads(capsys.readouterr().out)
    assert r_locked["solver"]["lock_feet"] and not r["solver"]["lock_feet"]
    locked, res_locked = edit_motion(load_bvh(short_walk), control.switch_legs, max_steps=3, baselines=False, lock_feet=True)
    np.testing.assert_allclose(load_bvh(locked_out).global_positions(), locked.global_positions(), atol=1e-2)
    assert not np.allclose(locked.global_positions(), motion.global_positions(), atol=1e-2)
    assert res_locked.to_dict()["realised_events"] == r_locked["realised_events"]


def test_edit_contacts_exits_1_when_the_written_feet_do_not_follow(short_walk, tmp_path, capsys):
    """A pattern no walk realises (both feet in the air for 40 frames) is reported unrealised, with the
    events it misses named, and the command exits 1 whatever the solver reports."""
    pattern = {"fps": 30.0, "left": [1] * 30 + [0] * 40 + [1] * 26, "right": [1] * 30 + [0] * 40 + [1] * 26}
    (tmp_path / "p.json").write_text(json.dumps(pattern))
    out = tmp_path / "e.bvh"
    rc = main(["edit-contacts", str(short_walk), "--contacts", str(tmp_path / "p.json"), "--max-steps", "3",
               "-o", str(out), "--json"])
    captured = capsys.readouterr()
    r = json.loads(captured.out)
    assert rc == 1 and r["realised"] is False and out.exists()
    missed = [e for e in r["requested_events"] if (e["change"], e["leg"], e["kind"], e["frame"]) not in
              {(x["change"], x["leg"], x["kind"], x["frame"]) for x in r["realised_events"]}]
    assert missed and "not realised" in captured.err
    assert f"{missed[0]['change']} {missed[0]['leg']} {missed[0]['kind']} at frame {missed[0]['frame']}" in captured.err


def test_edit_contacts_exits_1_when_a_foot_goes_through_the_floor(short_walk, tmp_path, capsys, monkeypatch):
    """Planted: an edit whose every event is there, by its labels and on the input's floor, with no swing asked,
    but a foot joint resting 3 cm below the input's: the report says the floor was not kept and the edit does not
    hold, and the command exits 1 naming that joint."""
    import dataclasses

    from jaxcontact import pipeline

    real = pipeline.edit_motion

    def sunk(*a, **k):
        motion, res = real(*a, **k)
        return motion, dataclasses.replace(res, realised=True, realised_on_input_rest=True, swings=(), rest_drop_cm=3.0)

    monkeypatch.setattr(pipeline, "edit_motion", sunk)
    rc = main(["edit-contacts", str(short_walk), "--switch-legs", "--max-steps", "3", "-o", str(tmp_path / "e.bvh"),
               "--json"])
    captured = capsys.readouterr()
    r = json.loads(captured.out)
    assert rc == 1 and r["realised"] and r["lifted"] and r["floor_kept"] is False and r["holds"] is False
    assert f"the foot joint {r['sunk_joint']} rests 3.0 cm below the input's floor" in captured.err
    assert r["sunk_joint"] in load_bvh(short_walk).skeleton.names


def test_edit_contacts_takes_the_added_steps_settings_where_the_pattern_adds_steps(short_walk, tmp_path, capsys):
    """``--objective feet`` with an added step takes ``FEET_ADDED_STEPS`` for the options it is not given
    (``--feet-settings by-edit``, the default), the library's defaults with ``--feet-settings default``, and an
    option given on the command line over either; the JSON's solver says which (solves cut short: 3 LM steps, no
    feet steps)."""
    from jaxcontact.control import feet as ft

    def solver(*extra):
        main(["edit-contacts", str(short_walk), "--add-steps", "1", "--objective", "feet", "--max-steps", "3",
              "--feet-steps", "0", "-o", str(tmp_path / "e.bvh"), "--json", *extra])
        return json.loads(capsys.readouterr().out)["solver"]

    by_edit = solver()
    assert by_edit["feet_settings"] == "added steps" and all(by_edit[k] == v for k, v in ft.FEET_ADDED_STEPS.items())
    plain = solver("--feet-settings", "default", "--feet-floor", "kept")
    assert plain["feet_settings"] == "default" and plain["feet_floor"] == "kept"
    assert (plain["feet_frames"], plain["feet_path"], plain["feet_swing"]) == (ft.FEET_FRAMES, ft.FEET_PATH, ft.FEET_SWING_LOSS)


def test_edit_contacts_refuses_bad_input_before_any_work(short_walk, tmp_path, capsys):
    out = str(tmp_path / "e.bvh")
    (tmp_path / "p.json").write_text(json.dumps({"fps": 30.0, "left": [1] * 95, "right": [0] * 95}))
    (tmp_path / "q.json").write_text(json.dumps({"fps": 30.0, "left": [1] * 96 + [0] * 4, "right": [1] * 100}))
    m = load_bvh(short_walk)
    save_bvh(tmp_path / "ten.bvh", m.replace(rotations=m.rotations[:10], translations=m.translations[:10]))
    cases = [(["--contacts", str(tmp_path / "p.json")], "95 frames, but the clip has 96"),
             (["--contacts", str(tmp_path / "q.json")], "a contact event at frame 96, beyond the clip's last frame 95"),
             (["--add-steps", "0"], "--add-steps must be 1, 2 or 3, got 0"),
             (["--remove-steps", "4"], "--remove-steps must be 1, 2 or 3, got 4"),
             (["--switch-legs", "--smoothing", "0"], "--start input"),
             (["--switch-legs", "--lam", "nan"], "--lam must be a finite number"),
             (["--switch-legs", "--objective", "feet", "--feet-mu", "-1"], "--feet-mu must be a finite number >= 0, got -1"),
             (["--switch-legs", "--objective", "feet", "--feet-swing-weight", "nan"],
              "--feet-swing-weight must be a finite number >= 0, got nan"),
             (["--switch-legs", "--objective", "feet", "--feet-lam", "inf"], "--feet-lam must be a finite number"),
             (["--switch-legs", "--drift-gain", "nan"], "--drift-gain must be in [0, 1]"),
             (["--switch-legs", "--paper-rules", "--mode", "position"], "--paper-rules sets --mode")]
    for extra, expect in cases:
        assert main(["edit-contacts", str(short_walk), *extra, "-o", out]) == 2, extra
        err = capsys.readouterr().err
        assert expect in err and "\n" not in err.strip(), (extra, err)
    assert main(["edit-contacts", str(tmp_path / "ten.bvh"), "--switch-legs", "-o", out]) == 2
    assert "10 frames at 30 fps; a contact edit needs at least the manifold's 64-frame window" in capsys.readouterr().err
    assert main(["edit-contacts", str(short_walk), "--switch-legs", "-o", str(tmp_path / "no" / "e.bvh")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "e.bvh").exists()


def test_project_with_a_scaled_or_borrowed_hip(short_walk, tmp_path, capsys):
    def travelled(path):
        root = load_bvh(path).global_positions()[:, 1]  # Hips (joint_Root, static, is joint 0)
        return float(np.linalg.norm(np.diff(root[:, [0, 2]], axis=0), axis=-1).sum())

    assert main(["project", str(short_walk), "-o", str(tmp_path / "a.bvh")]) == 0
    assert main(["project", str(short_walk), "-o", str(tmp_path / "b.bvh"), "--speed", "1.5"]) == 0
    ratio = travelled(tmp_path / "b.bvh") / travelled(tmp_path / "a.bvh")
    assert 1.5 * 0.85 < ratio < 1.5 * 1.15, ratio
    from jaxcontact.pipeline import project_motion  # the library writes what the command writes

    np.testing.assert_allclose(load_bvh(tmp_path / "b.bvh").global_positions(),
                               project_motion(load_bvh(short_walk), speed=1.5).global_positions(), atol=1e-2)
    for bad in ("0", "nan", "inf", "-1"):
        assert main(["project", str(short_walk), "-o", str(tmp_path / "c.bvh"), "--speed", bad]) == 2
        assert "--speed must be a finite number > 0" in capsys.readouterr().err
    for bad in ("fast", "1", "0", "nan", "-0.5"):
        assert main(["project", str(short_walk), "-o", str(tmp_path / "c.bvh"), "--stance", bad]) == 2
        assert "--stance must be 'fit' or a number between 0 and 1" in capsys.readouterr().err
    assert not (tmp_path / "c.bvh").exists()
    assert main(["project", str(short_walk), "-o", str(tmp_path / "c.bvh"), "--speed", "1.5", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)  # one line of JSON: what the written file has
    assert rep["stance_asked"] is None and rep["feet_steps"] == 0
    labels = jc.encode_motion(load_bvh(tmp_path / "c.bvh")).contacts
    np.testing.assert_allclose(rep["stance_written"], labels.mean(axis=0), atol=1e-6)
    long = str(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    assert main(["project", str(short_walk), "-o", str(tmp_path / "d.bvh"), "--hip-from", long]) == 0
    assert load_bvh(tmp_path / "d.bvh").num_frames == 96
    capsys.readouterr()
    assert main(["project", long, "-o", str(tmp_path / "e.bvh"), "--hip-from", str(short_walk)]) == 1
    assert "fewer than the clip's" in capsys.readouterr().err and not (tmp_path / "e.bvh").exists()
