"""Control through the hip: contact patterns by hand, the Eq. 6 objective's gradient, and a contact edit of a
real walk through the bundled f_δ."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS

import jaxcontact as jc
from jaxcontact import control, fdelta
from jaxcontact.metrics import contact_precision_recall


@pytest.fixture(scope="module")
def walk():
    return jc.encode_motion(jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"))


def test_patterns_by_hand(tmp_path):
    p = np.array([[1, 0], [1, 0], [1, 1], [0, 1], [0, 1]] + [[1, 1]] * 20 + [[0, 1]] * 3, np.float32)
    np.testing.assert_array_equal(control.switch_legs(p), p[:, ::-1])
    assert control.runs(p[:, 0]) == [(1, 0, 3), (0, 3, 5), (1, 5, 25), (0, 25, 28)]
    more = control.add_steps(p, 1, swing=6)  # the longest stance: right leg, frames 2-27; middle (2 + 28) // 2 = 15
    assert control.runs(more[:, 1]) == [(0, 0, 2), (1, 2, 12), (0, 12, 18), (1, 18, 28)]
    np.testing.assert_array_equal(more[:, 0], p[:, 0])
    (tmp_path / "p.json").write_text('{"fps": 30.0, "left": [1, 0, 1], "right": [0, 0, 2]}')
    with pytest.raises(ValueError, match="values must be 0 or 1; frame 2, right leg"):
        control.load_pattern(tmp_path / "p.json")
    (tmp_path / "q.json").write_text('{"fps": 60, "left": [1], "right": [0]}')
    with pytest.raises(ValueError, match="fps 60"):
        control.load_pattern(tmp_path / "q.json")
    (tmp_path / "r.json").write_text('{"fps": 30, "left": [1, 0], "right": [0, 1]}')
    with pytest.raises(ValueError, match="2 frames, but the clip has 5"):
        control.load_pattern(tmp_path / "r.json", frames=5)
    with pytest.raises(ValueError, match="too short"):
        control.add_steps(np.ones((6, 2)), 1, swing=6)
    (tmp_path / "s.txt").write_text("0 1\n1 1\n")  # not JSON: the error says what a pattern file is
    with pytest.raises(ValueError, match=r"s.txt: not valid JSON .*'left' and 'right' lists of 0 / 1 per frame at 30 fps"):
        control.load_pattern(tmp_path / "s.txt")
    (tmp_path / "t.json").write_text('{"left": [1, 0]}')
    with pytest.raises(ValueError, match="needs the keys 'left' and 'right'"):
        control.load_pattern(tmp_path / "t.json")


def test_a_footstep_in_a_long_stance_pulls_the_hip(walk):
    """Asking for a swing in the middle of a stance: the objective's gradient with respect to ĥ is non-zero
    there (through the smooth probability), so the solve starts moving the hip."""
    f = jc.load_fdelta()
    h = jnp.asarray(walk.hip[:96])
    states = np.asarray(fdelta.predict(f, h))
    leg = 0
    stance = max((r for r in control.runs(states[:, leg]) if r[0] == 1), key=lambda r: r[2] - r[1])
    mid = (stance[1] + stance[2]) // 2
    target = states.astype(np.float32).copy()
    target[mid - 3 : mid + 3, leg] = 0.0
    g = jax.grad(lambda hh: control.eq6_loss(f, hh, h, target, 1e-3, 1e-2))(h)
    assert np.all(np.isfinite(g)) and float(jnp.abs(g[mid - 6 : mid + 6]).max()) > 1e-3
    # through the paper's HardSigmoid the same objective would have no gradient on saturated frames
    sat = np.abs(np.asarray(fdelta.logits(f, h))[mid - 3 : mid + 3, leg]) > 3
    assert sat.any()


def test_switching_legs_on_a_real_walk(walk):
    """The default solve (from the shifted start) reaches the switched pattern in f_δ's states, every requested
    change is there, the path stays, and the report is consistent with the states."""
    f = jc.load_fdelta()
    h = jnp.asarray(walk.hip[:96])
    target = control.switch_legs(walk.contacts[:96])
    before = np.asarray(fdelta.predict(f, h))
    h_hat, rep = control.edit_hip(f, h, target)
    after = np.asarray(fdelta.predict(f, h_hat))
    assert float(rep.loss_after) < 0.1 * float(rep.loss_before)
    assert bool(rep.converged) and bool(rep.reached) and np.mean(before == target) < 0.6
    assert float(rep.agreement) == pytest.approx(float(np.mean(after == (target > 0.5))))
    c = contact_precision_recall([after], [target])
    assert c.recall > 0.9 and c.precision > 0.8
    p0, _ = jc.representation.integrate_hip(h)
    p1, _ = jc.representation.integrate_hip(h_hat)
    assert float(jnp.linalg.norm(p1 - p0, axis=-1).mean()) < 5.0  # the path stays (λ term)
    assert int(rep.steps) > 0 and rep.result.dtype == jnp.int32


def test_a_pattern_out_of_reach_is_not_reported_as_converged(walk):
    """Both feet off the ground on every other frame: the least-squares solver stops "successfully" at a point
    where f_δ disagrees with most of the pattern; the report says the pattern was not reached."""
    f = jc.load_fdelta()
    h = jnp.asarray(walk.hip[:64])
    flicker = np.repeat((np.arange(64) % 2)[:, None], 2, axis=1).astype(np.float32)
    _, rep = control.edit_hip(f, h, flicker)
    assert not bool(rep.reached) and not bool(rep.converged) and float(rep.agreement) < 0.8
    assert int(rep.steps) < 256  # the solver itself stopped; the pattern is what was out of reach


def test_speed_and_hip_replacement():
    h = jnp.asarray(np.random.default_rng(0).normal(size=(10, 3)), jnp.float32)
    s = control.scale_speed(h, 1.5)
    np.testing.assert_allclose(s[:, :2], 1.5 * h[:, :2], rtol=1e-6)
    np.testing.assert_array_equal(s[:, 2], h[:, 2])
    p, _ = jc.representation.integrate_hip(h)
    q, _ = jc.representation.integrate_hip(s)
    np.testing.assert_allclose(q, 1.5 * p, atol=1e-5)  # same turns, 1.5× the distance along the way
    np.testing.assert_array_equal(control.replace_hip(h[:4], h), h[:4])
    with pytest.raises(ValueError, match="fewer than the clip's 10"):
        control.replace_hip(h, h[:4])


def test_decode_along_refuses_hips_of_another_length(walk):
    m = jc.load_manifold()
    x, h = walk.features[:64], walk.hip[:64]
    with pytest.raises(ValueError, match=r"decode_along: hip must be \(56, 3\) for features of 56 frames, got \(64, 3\)"):
        control.decode_along(m, x[:56], h, h[:56])  # the clip's own hip longer than its features: was ignored
    with pytest.raises(ValueError, match=r"new_hip must be \(64, 3\) for features of 64 frames, got \(40, 3\)"):
        control.decode_along(m, x, h, h[:40])
    with pytest.raises(ValueError, match=r"hip must be \(56, 3\) for features of 56 frames"):  # through the edit
        control.edit_contacts(m, jc.load_fdelta(), x[:56], h, np.zeros((64, 2)), max_steps=1)


def test_shifted_start_moves_the_phase_and_keeps_the_low_frequencies(walk):
    """The solve's start for a pattern that is the clip's own f_δ states 7 frames later: the hip 7 frames later
    (edges held), its low frequencies replaced by the input's, against scipy's Gaussian filter in float64."""
    from scipy.ndimage import gaussian_filter1d

    f = jc.load_fdelta()
    h = np.asarray(walk.hip[:120], np.float64)
    idx = np.clip(np.arange(120) + 7, 0, 119)
    states = np.asarray(fdelta.predict(f, jnp.asarray(h, jnp.float32))).astype(np.float32)
    start = np.asarray(control.shifted_start(f, jnp.asarray(h, jnp.float32), states[idx]))
    want = h[idx] + gaussian_filter1d(h - h[idx], 12.0, axis=0, mode="nearest", truncate=3.0)
    np.testing.assert_allclose(start, want, atol=2e-5 * np.abs(h).max())
    # the clip's own states: no shift, the start is h itself
    np.testing.assert_array_equal(np.asarray(control.shifted_start(f, jnp.asarray(h, jnp.float32), states)),
                                  h.astype(np.float32))


def test_change_basis_against_scipy():
    """The smooth edit's unknowns: impulses at every 3rd frame (and the last), Gaussian-smoothed as scipy does
    with edges replicated, in float64."""
    from scipy.ndimage import gaussian_filter1d

    np.testing.assert_array_equal(control.edit.knots(10, 3.0), [0, 3, 6, 9])
    np.testing.assert_array_equal(control.edit.knots(11, 3.0), [0, 3, 6, 9, 10])
    np.testing.assert_array_equal(control.edit.knots(5, 0.5), [0, 1, 2, 3, 4])
    B = control.edit.change_basis(40, 3.0)
    assert B.shape == (40, 14)
    for col, k in enumerate(control.edit.knots(40, 3.0)):
        e = np.zeros(40)
        e[k] = 1.0
        np.testing.assert_allclose(B[:, col], gaussian_filter1d(e, 3.0, mode="nearest", truncate=3.0), atol=1e-7)


def test_remove_steps_fills_the_swing_nearest_the_middle():
    from jaxcontact.control import remove_steps

    # left:  stance 0-9, swing 10-15, stance 16-29; right: swing 0-3 (touches the start), stance 4-19, swing 20-25
    left = [1] * 10 + [0] * 6 + [1] * 14
    right = [0] * 4 + [1] * 16 + [0] * 6 + [1] * 4
    p = np.array([left, right], np.float32).T
    out = remove_steps(p, 1)  # swings inside the clip: left frames 10-15 (centre 13), right 20-25 (23); middle 14.5
    np.testing.assert_array_equal(out[:, 0], np.ones(30))
    np.testing.assert_array_equal(out[:, 1], p[:, 1])
    out2 = remove_steps(p, 2)
    np.testing.assert_array_equal(out2[:, 1], [0] * 4 + [1] * 26)  # the swing touching the start stays
    with pytest.raises(ValueError, match="no swing inside the clip"):
        remove_steps(p, 3)


def test_pause_frames_mark_a_removed_step_and_nothing_else():
    from jaxcontact.control import pause_frames, remove_steps, switch_legs

    # left:  stance 0-9, swing 10-15, stance 16-29; right: swing 0-3, stance 4-19, swing 20-25, stance 26-29
    left = [1] * 10 + [0] * 6 + [1] * 14
    right = [0] * 4 + [1] * 16 + [0] * 6 + [1] * 4
    p = np.array([left, right], np.float32).T
    # the left swing filled: both feet down on frames 4-19 (the right stance), which holds the whole swing 10-15
    np.testing.assert_array_equal(np.nonzero(pause_frames(p, remove_steps(p, 1)))[0], np.arange(4, 20))
    assert not pause_frames(p, p).any() and not pause_frames(p, switch_legs(p)).any()
    # a right foot a frame in the air at each end of the left swing (frames 9 and 16): the both-down run 10-15
    # still holds the whole filled swing; one that holds 2 of its 6 frames is no pause
    q = p.copy()
    q[[9, 16], 1] = 0
    filled = remove_steps(q, 1)
    assert filled[:, 0].all()
    np.testing.assert_array_equal(np.nonzero(pause_frames(q, filled))[0], np.arange(10, 16))
    short = q.copy()
    short[10:12, 0] = 1  # both down on 10-11 only: 2 of the swing's 6 frames
    assert not pause_frames(q, short).any()


def test_paused_hip_slows_all_three_channels_to_keep_by_hand():
    from scipy.ndimage import gaussian_filter1d

    from jaxcontact.control import paused_hip

    h = np.tile(np.array([[3.0, 1.0, 0.2]], np.float32), (40, 1))
    pause = np.zeros(40, bool)
    pause[15:27] = True
    out = np.asarray(paused_hip(h, pause, keep=0.25, ramp=2.0))
    w = 1.0 - 0.75 * np.clip(gaussian_filter1d(pause.astype(np.float64), 2.0, mode="nearest", truncate=3.0), 0, 1)
    np.testing.assert_allclose(out, h * w[:, None], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(out[21], 0.25 * h[21], rtol=1e-2)  # mid-pause: keep (the smoothed box reaches 0.997)
    np.testing.assert_array_equal(out[:5], h[:5])  # far from it: untouched


def test_shift_timing_holds_the_edges():
    from jaxcontact.control import shift_timing

    p = np.array([[1, 1, 0, 0, 1], [0, 0, 1, 1, 0]], np.float32).T
    np.testing.assert_array_equal(shift_timing(p, 2)[:, 0], [1, 1, 1, 1, 0])
    np.testing.assert_array_equal(shift_timing(p, -1)[:, 0], [1, 0, 0, 1, 1])
