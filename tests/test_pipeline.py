"""The library's file-to-file jobs: the rules a model runs by, and how a contact edit is judged on the
written animation (hand-made patterns, each event worked out by hand)."""

import json

import numpy as np
import pytest

from jaxcontact.core.checks import json_safe
from jaxcontact.core.rules import InferenceRules
from jaxcontact.pipeline import judge_events, judge_swings, requested_events


def pattern(left: str, right: str) -> np.ndarray:
    """A (F, 2) pattern from two strings of '#' (contact) and '.' (air)."""
    return np.stack([np.array([c == "#" for c in s], np.float32) for s in (left, right)], axis=1)


#                 frame 0         1         2         3
#                       0123456789012345678901234567890123456789
BEFORE = pattern("################........################",
                 "########........################........")
# one added step: the left stance 24..39 split by a swing at frames 28..33
ADDED = pattern("################........####......######",
                "########........################........")


def test_requested_events_of_an_added_step():
    # a lift-off at 28 and a touch-down at 34 on the left leg (0), nothing removed
    assert requested_events(BEFORE, ADDED) == [("add", 0, -1, 28), ("add", 0, 1, 34)]
    assert requested_events(BEFORE, BEFORE) == []


def test_an_added_step_is_realised_only_when_the_written_feet_lift():
    # written exactly as asked
    checks = judge_events(BEFORE, ADDED, ADDED)
    assert [(c.change, c.leg, c.kind, c.frame, c.found, c.realised) for c in checks] == [
        ("add", "left", "lift-off", 28, 28, True), ("add", "left", "touch-down", 34, 34, True)]
    # written two frames late at both ends: within the 3-frame tolerance
    late = pattern("################........######......####",
                   "########........################........")
    assert [c.found for c in judge_events(BEFORE, ADDED, late)] == [30, 36]
    assert all(c.realised for c in judge_events(BEFORE, ADDED, late))
    assert not any(c.realised for c in judge_events(BEFORE, ADDED, late, tolerance=1))
    # the planted failure: f_δ may say the foot lifts, the written foot stays down (the input as it is)
    planted = judge_events(BEFORE, ADDED, BEFORE)
    assert [c.realised for c in planted] == [False, False] and [c.found for c in planted] == [None, None]
    # the swing on the wrong leg does not count
    wrong_leg = pattern("################........################",
                        "########........################..####..")
    assert not any(c.realised for c in judge_events(BEFORE, ADDED, wrong_leg))


def test_one_written_event_serves_one_requested_event():
    # two requested lift-offs (frames 10 and 14), one written lift-off 2 frames from each (frame 12): only
    # one of them is realised (the earlier, on the tie)
    before = pattern("#" * 30, "#" * 30)
    target = pattern("##########..##....############", "#" * 30)
    written = pattern("############......############", "#" * 30)
    checks = judge_events(before, target, written)
    assert [(c.kind, c.frame) for c in checks] == [("lift-off", 10), ("touch-down", 12), ("lift-off", 14),
                                                   ("touch-down", 18)]
    assert [c.found for c in checks] == [12, None, None, 18]
    assert [c.realised for c in checks] == [True, False, False, True]


def test_a_removed_step_is_realised_only_when_the_foot_stays_planted():
    # remove the right leg's swing at 8..15: the right foot must stay down from frame 0 to 31
    target = pattern("################........################",
                     "################################........")
    req = requested_events(BEFORE, target)
    assert req == [("remove", 1, -1, 8), ("remove", 1, 1, 16)]
    assert all(c.realised for c in judge_events(BEFORE, target, target))
    # the foot lifts for 4 frames in the middle of the removed swing: not realised
    blip = pattern("################........################",
                   "##########....##################........")
    assert not any(c.realised for c in judge_events(BEFORE, target, blip))
    # a frame of air within the tolerance at the run's ends (frames 0-2 and 29-31) is forgiven
    edge = pattern("################........################",
                   ".###############################........")
    assert all(c.realised for c in judge_events(BEFORE, target, edge))


def test_an_added_swing_is_lifted_only_when_both_foot_joints_clear_the_height_test():
    """ADDED asks the left leg for a swing at frames 28-33. Heights (cm above the input's rest) by hand: the
    toe raised 12 cm with the ankle at 3 cm (a heel rocking on the floor, which the labels read as off it when it
    moves fast) is not lifted, its peak the lower joint's 3 cm; both joints at 6 cm on one frame lift it; the
    walk's own swings (BEFORE's) are not asked."""
    F = len(BEFORE)
    rock = np.zeros((F, 4))
    rock[28:34, 0], rock[28:34, 1] = 3.0, 12.0  # left ankle, left toe
    rock[16:24, 0:2] = 10.0  # the left leg's own swing: not asked, not listed
    (c,) = judge_swings(BEFORE, ADDED, rock)
    assert (c.leg, c.start, c.stop, c.lifted) == ("left", 28, 34, False) and c.peak_cm == pytest.approx(3.0)
    step = rock.copy()
    step[31, 0] = 6.0
    step[31, 1] = 6.5
    (c,) = judge_swings(BEFORE, ADDED, step)
    assert c.lifted and c.peak_cm == pytest.approx(6.0)
    assert not judge_swings(BEFORE, ADDED, step, clearance=6.0)[0].lifted  # above, not at
    # an unchanged pattern asks for no swing
    assert judge_swings(BEFORE, BEFORE, step) == []
    with pytest.raises(ValueError, match=r"heights must be \(40, 4\)"):
        judge_swings(BEFORE, ADDED, step[:, :2])


def test_judge_events_refuses_patterns_of_different_shapes():
    with pytest.raises(ValueError, match="one \\(F, 2\\) shape"):
        judge_events(BEFORE, ADDED, BEFORE[:-1])


def test_json_safe_writes_null_for_non_finite_numbers():
    d = json_safe({"a": float("nan"), "b": [np.float32(np.inf), np.int64(3)], "c": np.bool_(True), "d": np.ones(2)})
    assert json.dumps(d, allow_nan=False) == '{"a": null, "b": [null, 3], "c": true, "d": [1.0, 1.0]}'


def test_messages_show_plain_numbers():
    from jaxcontact.core.checks import check_number

    with pytest.raises(ValueError, match=r"^speed must be a finite number > 0, got 0.0$"):
        check_number("speed", np.float32(0.0), 0.0, above=True)
    with pytest.raises(ValueError, match=r"got nan$"):
        InferenceRules(drift_gain=np.float64("nan"))


def test_solver_status_never_says_converged_for_a_pattern_f_delta_does_not_read():
    from jaxcontact.pipeline import solver_status

    assert solver_status("successful", True, 0.97) == "converged"
    # Levenberg-Marquardt stops "successfully" at a local minimum where f_δ reads 55 % of the pattern
    assert solver_status("successful", False, 0.553) == "not converged: stopped where f_δ reads 55% of the pattern"
    assert solver_status("nonlinear_max_steps_reached", False, 0.99) == "not converged: nonlinear max steps reached"


def test_realise_contacts_brings_the_written_feet_to_the_contact_motions_footfalls(monkeypatch):
    """``transfer_motion(..., realise_contacts=True)`` at contact weight 1: the written animation's labels
    match the contact motion's own, frame by frame, at least as well as the dial alone does and better than
    they match the content's; it refuses a weight other than 1, a contact motion shorter than the content and
    the foot lock beside it, before any work. The feet solve takes the steps its numbers were measured with:
    200, or 400 where the contact motion's footfalls pause the walk (the edits' own choice then; pinning 200 for
    both lost a tenth of a validation pair's precision). The written animation is judged here after 60 steps of
    that solve (on this pair the labels match as well at 60 as at 200)."""
    import jaxcontact as jc
    from helpers import CLIPS

    from jaxcontact.metrics import contact_precision_recall

    content = jc.load_bvh(CLIPS / "dataset-2_walk_normal_017.bvh.gz").frames(0, 96)
    contact = jc.load_bvh(CLIPS / "dataset-2_walk_exhausted_005.bvh.gz")
    w = {"style": 1.0, "contact": 1.0, "trajectory": 0.0}
    enc = lambda m: jc.encode_motion(m)  # noqa: E731
    target, own = enc(contact).contacts[:96], enc(content).contacts
    plain = enc(jc.transfer_motion(content, contact, weights=w)).contacts
    from jaxcontact import pipeline

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "REALISE_FEET_STEPS", 60)
        done = enc(jc.transfer_motion(content, contact, weights=w, realise_contacts=True)).contacts
    f1 = lambda a, b: (lambda c: 2 * c.precision * c.recall / max(c.precision + c.recall, 1e-9))(  # noqa: E731
        contact_precision_recall([a], [b]))
    assert f1(done, target) >= f1(plain, target) - 0.05 and f1(done, target) > 0.6 and f1(done, own) < 0.5
    with pytest.raises(ValueError, match="needs contact weight 1, got 0.5"):
        jc.transfer_motion(content, contact, weights={"contact": 0.5}, realise_contacts=True)
    with pytest.raises(ValueError, match="choose one"):
        jc.transfer_motion(content, contact, weights=w, realise_contacts=True, lock_feet=True)
    with pytest.raises(ValueError, match="must be at least as long"):
        jc.transfer_motion(jc.load_bvh(CLIPS / "dataset-2_walk_normal_017.bvh.gz"), contact.frames(0, 100),
                           weights=w, realise_contacts=True)
    asked = []  # the step counts as measured, more where the walk pauses: edit_motion picks (its lock test)
    monkeypatch.setattr(pipeline, "edit_motion", lambda motion, target, **kw: (asked.append(kw["feet_steps"]), (motion, None))[1])
    jc.transfer_motion(content, contact, weights=w, realise_contacts=True)
    assert asked == [(200, 400)]


def test_feet_stop_stops_only_where_the_written_edit_holds(monkeypatch):
    """``feet_stop``: the feet solve ends at a judgement (before it, or every 40 steps) whose animation realises
    every requested event with its feet skating at most ``FEET_STOP_SKATING`` times the input's, judged here
    again on the returned motion with the metrics' own Fv; the motion is the one the same solve cut at that step
    gives. With a skating bound no animation meets, the solve takes every step and its result is the realising
    judgement whose feet skate least, as the same solve cut there gives it; a judgement that does not realise
    the edit (by its own labels, with its feet measured from the input's rest heights, and with no foot sunk
    through the input's floor) is never the result while one that does exists."""
    import functools

    import jaxcontact as jc
    from helpers import CLIPS

    from jaxcontact import control, pipeline
    from jaxcontact.metrics import clip_foot_skating

    walk = jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz").frames(0, 96)
    add = functools.partial(control.add_steps, n=1)
    kw = dict(objective="feet", feet_steps=120, baselines=False, feet_swing="log", feet_settings="default")
    fv = lambda m: clip_foot_skating(jc.encode_motion(m))  # noqa: E731
    monkeypatch.setattr(pipeline, "FEET_STOP_SKATING", 10.0)
    out, res = jc.edit_motion(walk, add, feet_stop=True, **kw)
    steps = res.solver["feet_steps"]
    assert steps % pipeline.FEET_CHECK_EVERY == 0 and steps < 120  # stopped at a judgement, before the last step
    assert res.realised and all(e.realised for e in res.events) and fv(out) <= 10.0 * fv(walk)
    # the same solve cut at that judgement, without the stop
    same, again = jc.edit_motion(walk, add, feet_stop=False, **{**kw, "feet_steps": steps})
    assert again.solver["feet_steps"] == steps
    np.testing.assert_array_equal(np.asarray(out.rotations), np.asarray(same.rotations))
    # no animation skates less than nothing: every step taken; each judgement's written animation and whether it
    # realised the edit (every event by its own labels and from the input's rest heights, every swing lifted) kept
    written, verdicts = [], []
    real_written, real_judge = pipeline._written, pipeline._judge_written
    monkeypatch.setattr(pipeline, "_written", lambda *a, **k: written.append(real_written(*a, **k)) or written[-1])
    monkeypatch.setattr(pipeline, "_judge_written", lambda *a, **k: verdicts.append(real_judge(*a, **k)) or verdicts[-1])
    monkeypatch.setattr(pipeline, "FEET_STOP_SKATING", 0.0)
    least, res0 = jc.edit_motion(walk, add, feet_stop=True, **kw)
    monkeypatch.setattr(pipeline, "_written", real_written)
    monkeypatch.setattr(pipeline, "_judge_written", real_judge)
    assert len(written) == 4  # the judgements at steps 0, 40, 80 and 120, nothing written after them
    judged = {k: (m, all(e.realised for e in ev + held) and all(c.lifted for c in sw))
              for k, m, (ev, held, sw) in zip(range(0, 121, 40), written, verdicts)}
    np.testing.assert_array_equal(np.asarray(judged[steps][0].rotations), np.asarray(same.rotations))  # the same solve
    cut = res0.solver["feet_steps"]
    assert res0.realised and cut % pipeline.FEET_CHECK_EVERY == 0 and judged[cut][1]
    np.testing.assert_array_equal(np.asarray(least.rotations), np.asarray(judged[cut][0].rotations))
    assert all(fv(least) <= fv(m) + 1e-9 for m, realised in judged.values() if realised)
    assert not all(realised for _, realised in judged.values())  # some judgement did not realise it (the test has teeth)
    # a judgement realises the edit only when the feet measured from the input's rest heights show it too: planted
    # here as never (those labels are the input's own), the solve takes every step and returns its last state
    import jaxcontact.representation.contacts as rc

    monkeypatch.setattr(pipeline, "FEET_STOP_SKATING", 10.0)
    unedited = jc.encode_motion(walk).contacts
    monkeypatch.setattr(rc, "contacts_from_rest", lambda positions, feet, rest: unedited)
    never, res_n = jc.edit_motion(walk, add, feet_stop=True, **{**kw, "feet_steps": 80})
    assert res_n.solver["feet_steps"] == 80 and not res_n.realised_on_input_rest
    np.testing.assert_array_equal(np.asarray(never.rotations), np.asarray(judged[80][0].rotations))
    monkeypatch.undo()
    monkeypatch.setattr(pipeline, "FEET_STOP_SKATING", 10.0)
    # nor when no foot may rest lower than the input's by any amount (planted: no floor is kept): every step taken,
    # the last state returned, reported as not holding for the floor
    monkeypatch.setattr(pipeline, "FLOOR_SINK_CM", -100.0)
    sunk, res_s = jc.edit_motion(walk, add, feet_stop=True, **{**kw, "feet_steps": 40})
    assert res_s.solver["feet_steps"] == 40 and not res_s.floor_kept and not res_s.holds
    np.testing.assert_array_equal(np.asarray(sunk.rotations), np.asarray(judged[40][0].rotations))
    monkeypatch.undo()
    monkeypatch.setattr(pipeline, "FEET_STOP_SKATING", 10.0)
    # a solve that loses the edit after a judgement realised it (planted: after that step the solve's result is
    # its start again): the first realising judgement is the result, as the same solve cut there gives it
    from jaxcontact.control import feet as ft

    real, start = ft.feet_result, {}

    def forgetting(model, fdelta, mus, h_start, state, smoothing=3.0):
        start.setdefault("state", state)
        return real(model, fdelta, mus, h_start, start["state"] if int(state.steps) > steps else state, smoothing)

    monkeypatch.setattr(ft, "feet_result", forgetting)
    out, res = jc.edit_motion(walk, add, feet_stop=True, **kw)
    assert res.realised and res.solver["feet_steps"] == steps
    np.testing.assert_array_equal(np.asarray(out.rotations), np.asarray(same.rotations))


def test_lock_feet_plants_the_requested_stances_and_the_edit_is_judged_on_the_locked_animation():
    """``edit_motion(lock_feet=True)``: the same solve, then the legs locked by IK on the written animation's own
    stance frames. Only the legs' rotations change; on the unlocked animation's stance frames the locked ankles
    move less (positions by FK of the written files' channels); the labels and events reported are the locked
    animation's own. Also ``feet_steps`` given as a pair ``(walking, paused)``: the count taken by whether the
    walk pauses."""
    import functools

    import jaxcontact as jc
    from helpers import CLIPS

    from jaxcontact import control

    walk = jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz").frames(0, 96)
    # the feet stop test's settings and clip, so that the two share their compiled programs
    kw = dict(objective="feet", feet_steps=40, feet_stop=False, baselines=False, feet_swing="log", feet_settings="default")
    add = functools.partial(control.add_steps, n=1)
    # feet_steps given as a pair (walking, paused): an added step does not pause the walk, so the first is taken
    free, res_free = jc.edit_motion(walk, add, **{**kw, "feet_steps": (40, 0)})
    assert res_free.solver["feet_steps"] == 40
    locked, res = jc.edit_motion(walk, add, lock_feet=True, **kw)
    assert res.solver["lock_feet"] and not res_free.solver["lock_feet"]
    names = walk.skeleton.names
    legs = [j for j, n in enumerate(names) if any(t in n for t in ("UpperLeg", "LowerLeg", "Foot", "Toes"))]
    others = [j for j in range(len(names)) if j not in legs]
    np.testing.assert_array_equal(locked.rotations[:, others], free.rotations[:, others])
    assert not np.array_equal(locked.rotations[:, legs], free.rotations[:, legs])
    stance = res_free.labels
    def stance_steps(m):  # the ankles' and toes' steps (cm) on each leg's stance frames, both legs together
        p = m.global_positions()
        steps = []
        for leg, side in enumerate("LR"):
            foot = [names.index(f"Foot_{side}"), names.index(f"Toes_{side}")]
            on = stance[1:, leg] & stance[:-1, leg]
            steps.append(np.linalg.norm(np.diff(p[:, foot], axis=0), axis=-1)[on].ravel())
        return np.concatenate(steps)

    assert stance_steps(locked).mean() < 0.95 * stance_steps(free).mean()
    np.testing.assert_array_equal(res.labels, jc.encode_motion(locked).contacts)
    # ... and planted as pausing everywhere, the second
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(control, "pause_frames", lambda base, target: np.ones(len(target), bool))
        assert jc.edit_motion(walk, add, **{**kw, "feet_steps": (40, 0)})[1].solver["feet_steps"] == 0
    with pytest.raises(ValueError, match="a pair"):
        jc.edit_motion(walk, add, **{**kw, "feet_steps": (40, 0, 1)})
    # feet_settings "by-edit": an added step takes FEET_ADDED_STEPS for the options left None (feet_swing was given),
    # a removed one, which pauses the walk, FEET_PAUSED_EDITS (the defaults with the floor kept), switched legs
    # FEET_OTHER_EDITS (the floor kept and the written path), "default" the defaults
    from jaxcontact.control import feet as ft

    by_edit = {**kw, "feet_steps": 0, "feet_settings": "by-edit"}
    solver = jc.edit_motion(walk, add, **by_edit)[1].solver
    assert solver["feet_settings"] == "added steps" and solver["feet_swing"] == "log"
    assert all(solver[k] == v for k, v in ft.FEET_ADDED_STEPS.items() if k != "feet_swing")
    remove = functools.partial(control.remove_steps, n=1)
    solver = jc.edit_motion(walk, remove, **by_edit)[1].solver
    assert solver["feet_settings"] == "paused walk" and (solver["feet_floor"], solver["feet_path"]) == ("kept", "hip")
    assert all(solver[k] == v for k, v in ft.FEET_PAUSED_EDITS.items() if k != "feet_swing")
    solver = jc.edit_motion(walk, control.switch_legs, **by_edit)[1].solver
    assert solver["feet_settings"] == "other edits"
    assert (solver["feet_floor"], solver["feet_path"]) == ("kept", "written")
    assert all(solver[k] == v for k, v in ft.FEET_OTHER_EDITS.items() if k != "feet_swing")
    solver = jc.edit_motion(walk, remove, **{**by_edit, "feet_settings": "default"})[1].solver
    assert solver["feet_settings"] == "default" and (solver["feet_floor"], solver["feet_path"]) == ("own", "hip")
    with pytest.raises(ValueError, match="feet_settings must be one of"):
        jc.edit_motion(walk, add, **{**kw, "feet_settings": "added"})


def test_a_dial_that_needs_a_gait_says_where_it_found_none(tmp_path, capsys):
    """The bundled timing contact dial re-times two gaits: on a content that stands still (one frame of a
    walk held for 128 frames, so f_δ's feet never alternate) ``transfer_motion(report=True)`` names every
    window as having no gait for it, and the command line says so on standard error and in its JSON; on a
    real walk it names none; at contact weight 0 the dial does nothing and nothing is reported."""
    import jaxcontact as jc
    from helpers import CLIPS

    from jaxcontact.cli import main

    walk = jc.load_bvh(CLIPS / "dataset-2_walk_normal_017.bvh.gz").frames(0, 128)
    held = walk.replace(rotations=np.repeat(walk.rotations[40:41], 128, 0),
                        translations=np.repeat(walk.translations[40:41], 128, 0))
    style = CLIPS / "dataset-2_walk_elderly_012.bvh.gz"
    w = {"style": 1.0, "contact": 0.5, "trajectory": 0.0}
    _, still = jc.transfer_motion(held, style, weights=w, report=True)
    assert len(still.windows) == 3 and still.no_gait == {"contact": still.windows}
    assert "no steady gait in 3 of 3 windows (0.0-4.3 s)" in still.message()
    _, walking = jc.transfer_motion(walk, style, weights=w, report=True)
    assert walking.no_gait == {"contact": ()} and walking.message() is None
    _, off = jc.transfer_motion(held, style, weights={"style": 1.0}, report=True)
    assert off.no_gait == {} and off.message() is None
    jc.save_bvh(tmp_path / "held.bvh", held)
    assert main(["transfer", "--content", str(tmp_path / "held.bvh"), "--style", str(style), "--contact-weight", "0.5",
                 "-o", str(tmp_path / "out.bvh"), "--json"]) == 0
    out, err = capsys.readouterr()
    assert "note: no steady gait in 3 of 3 windows" in err and "timing contact dial" in err
    assert json.loads(out)["windows_without_gait"] == {"contact": [[a, b] for a, b in still.windows]}
