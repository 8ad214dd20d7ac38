"""Contact labels, body-part graph, dataset adapters, split, statistics and cache. / Metrics on hand-made cases with known answers."""

import numpy as np
import pytest
from scipy import linalg

from jaxcontact import metrics as M


def test_contact_events():
    from jaxcontact.metrics import contact_events

    c = np.array([[0, 1], [1, 1], [1, 0], [0, 0], [1, 0]])
    assert sorted(contact_events(c)) == [(0, -1, 3), (0, 1, 1), (0, 1, 4), (1, -1, 2)]


def clip(left, right):
    return np.stack([np.array(left), np.array(right)], -1)


def test_perfect_prediction():
    c = clip([0, 1, 1, 0, 0, 1], [1, 1, 0, 0, 1, 1])
    r = M.contact_precision_recall([c], [c])
    assert (r.matched, r.predicted, r.reference) == (5, 5, 5)
    assert r.precision == 1.0 and r.recall == 1.0


def test_one_clip_as_two_arrays_and_clips_that_do_not_pair():
    p, r = clip([0, 1, 1, 0, 0, 1], [1, 1, 0, 0, 1, 1]), clip([0, 0, 1, 1, 0, 1], [1, 1, 0, 0, 1, 1])
    # p's events: left down 1, up 3, down 5; right up 2, down 4. r's: left down 2, up 4, down 5; right the same
    one = M.contact_precision_recall(p, r)  # two (F, 2) arrays: one clip, not F clips of two frames
    assert (one.matched, one.predicted, one.reference) == (5, 5, 5)
    assert M.contact_precision_recall(p[None], r[None]) == one == M.contact_precision_recall([p], [r])
    with pytest.raises(ValueError, match="2 predicted clips but 1 reference clips"):
        M.contact_precision_recall([p, p], [r])
    with pytest.raises(ValueError, match=r"clip 0: predicted contacts \(6, 2\) but reference \(5, 2\)"):
        M.contact_precision_recall(p, r[:5])


def test_f1_by_hand():
    assert M.ContactCounts(1, 2, 1).f1 == pytest.approx(2 / 3)  # P 1/2, R 1
    assert M.ContactCounts(3, 4, 6).f1 == pytest.approx(2 * 0.75 * 0.5 / 1.25)
    assert M.ContactCounts(0, 3, 2).f1 == 0.0 and np.isnan(M.ContactCounts(0, 0, 0).f1)


def test_no_events_at_all():
    c = clip([1, 1, 1], [0, 0, 0])
    r = M.contact_precision_recall([c], [c])
    assert (r.matched, r.predicted, r.reference) == (0, 0, 0)
    # no predicted events: precision 0 (nothing found); no reference events: recall undefined
    assert r.precision == 0.0 and np.isnan(r.recall)
    # nothing predicted but one reference event: precision 0, recall 0
    r = M.contact_precision_recall([clip([1, 1, 1], [0, 0, 0])], [clip([1, 1, 0], [0, 0, 0])])
    assert r.precision == 0.0 and r.recall == 0.0
    # a clip without reference events adds nothing to the pooled recall, but its false alarms count
    with_events = (clip([1, 1, 0, 0], [0, 0, 0, 0]), clip([1, 1, 0, 0], [0, 0, 0, 0]))
    silent = (clip([1, 0, 0, 0], [0, 0, 0, 0]), clip([1, 1, 1, 1], [0, 0, 0, 0]))
    r = M.contact_precision_recall([with_events[0], silent[0]], [with_events[1], silent[1]])
    assert (r.matched, r.predicted, r.reference) == (1, 2, 1)
    assert r.recall == 1.0 and r.precision == 0.5


def test_events_at_the_clip_border():
    # a touch-down at frame 1 (the first possible) and a lift-off at the last frame
    ref = clip([0, 1, 1, 1, 0], [0, 0, 0, 0, 0])
    pred = clip([1, 1, 1, 1, 1], [0, 0, 0, 0, 0])  # no events
    r = M.contact_precision_recall([pred], [ref])
    assert (r.matched, r.predicted, r.reference) == (0, 0, 2)
    shifted = clip([0, 0, 1, 1, 1], [0, 0, 0, 0, 0])  # touch-down one frame late; lift-off missing
    r = M.contact_precision_recall([shifted], [ref])
    assert (r.matched, r.predicted, r.reference) == (1, 1, 2)
    assert r.precision == 1.0 and r.recall == 0.5


def test_tolerance_is_less_than_two_frames():
    ref = clip([0, 0, 0, 1, 1, 1, 1, 1], [0] * 8)
    one_late = clip([0, 0, 0, 0, 1, 1, 1, 1], [0] * 8)
    two_late = clip([0, 0, 0, 0, 0, 1, 1, 1], [0] * 8)
    assert M.contact_precision_recall([one_late], [ref]).matched == 1
    assert M.contact_precision_recall([two_late], [ref]).matched == 0


def test_two_predictions_near_one_reference_event():
    # reference: one touch-down at frame 4. prediction: touch-downs at frames 3 and 5 (with a lift-off at
    # 4 between them). Only one touch-down can match it (one-to-one); the lift-off matches nothing.
    ref = clip([0, 0, 0, 0, 1, 1, 1, 1], [0] * 8)
    pred = clip([0, 0, 0, 1, 0, 1, 1, 1], [0] * 8)
    r = M.contact_precision_recall([pred], [ref])
    assert (r.matched, r.predicted, r.reference) == (1, 3, 1)
    assert r.precision == pytest.approx(1 / 3) and r.recall == 1.0


def test_leg_and_kind_must_agree_and_counts_pool():
    ref = clip([0, 1, 1, 1], [1, 1, 1, 1])
    pred = clip([1, 1, 1, 1], [0, 1, 1, 1])  # the same event on the other leg
    r = M.contact_precision_recall([pred], [ref])
    assert r.matched == 0
    lift = clip([1, 0, 0, 0], [1, 1, 1, 1])  # a lift-off where the reference has a touch-down
    assert M.contact_precision_recall([lift], [ref]).matched == 0
    both = M.contact_precision_recall([ref, pred], [ref, ref])
    assert (both.matched, both.predicted, both.reference) == (1, 2, 2)
    with pytest.raises(ValueError, match="clip 0"):
        M.contact_precision_recall([ref[:3]], [ref])


def test_greedy_prefers_the_closest_match():
    # predicted touch-downs at 2 and 5, reference at 3 and 4: 2↔3 (Δ1) and 5↔4 (Δ1) both match
    pred = clip([0, 0, 1, 0, 0, 1, 1], [0] * 7)
    ref = clip([0, 0, 0, 1, 1, 1, 1], [0] * 7)
    ref2 = clip([0, 0, 0, 1, 0, 0, 0], [0] * 7)  # touch-down 3, lift-off 4
    assert M.match_events(M.contact_events(pred), M.contact_events(ref)) == 1
    assert M.match_events([(0, 1, 2), (0, 1, 5)], [(0, 1, 3), (0, 1, 4)]) == 2
    assert M.match_events([(0, 1, 3)], [(0, 1, 2), (0, 1, 3)]) == 1
    assert M.contact_events(ref2) == [(0, 1, 3), (0, -1, 4)]


def test_foot_skating_by_hand():
    # one joint sliding 1 cm per frame along x on the floor: weight 1 → Fv = 1
    F = 5
    p = np.zeros((F, 1, 3))
    p[:, 0, 0] = np.arange(F)
    assert M.foot_skating(p) == pytest.approx(1.0)
    # at h = H (2.5 cm) the weight is 2 − 2 = 0; at h = H/2 it is 2 − √2
    p[:, 0, 1] = 2.5
    assert M.foot_skating(p) == pytest.approx(0.0)
    p[:, 0, 1] = 1.25
    assert M.foot_skating(p) == pytest.approx(2 - np.sqrt(2))
    # vertical motion does not count; a still foot gives 0
    q = np.zeros((F, 2, 3))
    q[:, 0, 1] = np.linspace(0, 1, F)
    assert M.foot_skating(q) == 0.0


def test_foot_skating_by_contact_by_hand():
    # leg 0: an ankle and a toe sliding 1 cm per frame on the floor; leg 1: an ankle sliding 2 cm per frame
    # at h = 1.25 cm (weight 2 − √2). Leg 0 is in contact on frames 0–2, leg 1 on frames 2–4.
    F = 5
    p = np.zeros((F, 3, 3))
    p[:, 0, 0] = p[:, 1, 0] = np.arange(F)
    p[:, 2, 2] = 2.0 * np.arange(F)
    p[:, 2, 1] = 1.25
    c = np.zeros((F, 2), int)
    c[0:3, 0] = 1
    c[2:5, 1] = 1
    on, air = M.foot_skating_by_contact(p, c, [0, 0, 1])
    w = 2 - np.sqrt(2)
    # 4 steps × 3 joints = 12: leg 0 on contact at steps 0–1 (2 joints × 2 steps × 1 cm), in the air at steps 2–3;
    # leg 1 in the air at steps 0–1, on contact at steps 2–3 (2 steps × 2w cm)
    assert on == pytest.approx((4 + 4 * w) / 12) and air == pytest.approx((4 + 4 * w) / 12)
    assert on + air == pytest.approx(M.foot_skating(p))
    c[:, 1] = 0  # a contact must hold at both frames of a step: leg 1 never in contact now
    on, air = M.foot_skating_by_contact(p, c, [0, 0, 1])
    assert on == pytest.approx(4 / 12) and air == pytest.approx((4 + 8 * w) / 12)
    with pytest.raises(ValueError, match="legs"):
        M.foot_skating_by_contact(p, c, [0, 0, 2])
    with pytest.raises(ValueError, match="frames"):
        M.foot_skating_by_contact(p, c[:4], [0, 0, 1])


def test_trajectory_error_by_hand():
    a = np.zeros((4, 3))
    b = np.zeros((4, 3))
    b[:, 0] = 3.0
    b[:, 2] = 4.0
    xz, ang = M.trajectory_error(a, np.zeros(4), b, np.full(4, 0.1))
    assert xz == pytest.approx(5.0) and ang == pytest.approx(0.1)
    # headings wrap: π − 0.1 vs −π + 0.1 differ by 0.2
    _, ang = M.trajectory_error(a, np.full(4, np.pi - 0.1), a, np.full(4, -np.pi + 0.1))
    assert ang == pytest.approx(0.2)


def test_route_distance_and_time_lost_by_hand():
    # the route: 0 -> 100 cm along x, then 100 cm along z (an L), 3 frames at 1 fps
    route = np.array([[0, 0, 0], [100, 0, 0], [100, 0, 100]], np.float64)
    pos = np.array([[50, 0, 3], [104, 0, 50], [100, 0, 100], [-6, 0, -8]], np.float64)
    # nearest points: (50, 0) on the first leg (3 cm), (100, 50) on the second (4 cm), the corner end (0), the start (10)
    np.testing.assert_allclose(M.route_distance(pos, route), [3.0, 4.0, 0.0, 10.0], atol=1e-12)
    # a path that waits a frame and covers 100 of the route's 200 cm arrives 1 s late; one that goes on 50 cm
    # further arrives 0.5 s early at the route's 100 cm/s
    late = np.array([[0, 0, 0], [0, 0, 0], [100, 0, 0]], np.float64)
    assert M.time_lost(late, route, fps=1.0) == pytest.approx(1.0)
    far = np.array([[0, 0, 0], [100, 0, 0], [100, 0, 150]], np.float64)
    assert M.time_lost(far, route, fps=1.0) == pytest.approx(-0.5)
    assert M.time_lost(route, route, fps=1.0) == 0.0


def test_frechet_distance_against_scipy():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(500, 6)) @ rng.normal(size=(6, 6))
    y = rng.normal(size=(400, 6)) @ rng.normal(size=(6, 6)) + 0.5
    cx, cy = np.cov(x, rowvar=False), np.cov(y, rowvar=False)
    ref = np.sum((x.mean(0) - y.mean(0)) ** 2) + np.trace(cx + cy - 2 * linalg.sqrtm(cx @ cy).real)
    assert M.frechet_distance(x, y) == pytest.approx(ref, rel=1e-8)
    assert M.frechet_distance(x, x) == pytest.approx(0.0, abs=1e-8)
    # two 1-D Gaussians: (μ1 − μ2)² + (σ1 − σ2)²
    g1 = np.array([-1.0, 1.0] * 500)[:, None]
    g2 = 3.0 + 2.0 * g1
    s1, s2 = np.std(g1, ddof=1), np.std(g2, ddof=1)
    assert M.frechet_distance(g1, g2) == pytest.approx(9.0 + (s1 - s2) ** 2)
    with pytest.raises(ValueError, match=r"x must be \(N, D\) with N >= 2 .* got \(1, 6\)"):  # was LinAlgError
        M.frechet_distance(x[:1], y)
    with pytest.raises(ValueError, match="y must be"):
        M.frechet_distance(x, y[:, 0])
    with pytest.raises(ValueError, match="x has 6 features, y 5"):
        M.frechet_distance(x, y[:, :5])
    with pytest.raises(ValueError, match="y has non-finite values"):
        M.frechet_distance(x, np.where(y > 3, np.nan, y))


def test_closest_first_matching_where_in_order_matching_differs():
    """Touch-downs predicted at 4 and 5, reference at 5 and 6 (tolerance 1). Matching in time order would pair
    4↔5 and 5↔6 (2 matches); closest first pairs 5↔5 (Δ0), after which 4 has no free partner within 1 frame
    and 6 none either: 1 match, precision 1/2, recall 1/2."""
    pred = clip([0, 0, 0, 0, 1, 0, 1, 1], [0] * 8)
    assert M.contact_events(pred) == [(0, 1, 4), (0, -1, 5), (0, 1, 6)]
    r = M.contact_precision_recall([pred], [clip([0, 0, 0, 0, 0, 1, 1, 1], [0] * 8)])
    assert (r.matched, r.predicted, r.reference) == (1, 3, 1)
    assert M.match_events([(0, 1, 4), (0, 1, 5)], [(0, 1, 5), (0, 1, 6)]) == 1
    # a contact track shifted later by one frame keeps all 8 events matched; by two frames, none (and the
    # touch-down at frame 8 of the right leg leaves the clip)
    ref = clip([0, 1, 1, 0, 0, 1, 1, 0, 0, 0], [1, 0, 0, 0, 1, 1, 0, 0, 1, 1])
    for shift, matched, predicted in ((1, 8, 8), (2, 0, 7)):
        shifted = np.concatenate([np.repeat(ref[:1], shift, axis=0), ref[:-shift]])
        r = M.contact_precision_recall([shifted], [ref])
        assert (r.matched, r.predicted, r.reference) == (matched, predicted, 8), shift


def test_event_offsets_by_hand():
    from jaxcontact.metrics import event_offsets

    ref = np.zeros((20, 2), int)
    ref[5:10, 0] = 1  # left: down at 5, up at 10
    ref[12:15, 1] = 1  # right: down at 12, up at 15
    pred = np.zeros((20, 2), int)
    pred[4:12, 0] = 1  # one frame early, two late
    pred[1:3, 1] = 1  # a right stance far from the reference's (beyond 5 frames of 12 and 15: both unmatched)
    pred[16:18, 0] = 1  # a left stance with no reference event near
    r = event_offsets(pred, ref)
    assert r["touch_down"].tolist() == [-1] and r["lift_off"].tolist() == [2] and r["unmatched"] == 2
    # the nearest of two, the earlier on a tie; offsets beyond max_offset count as unmatched
    pred = np.zeros((20, 2), int)
    pred[3:4, 0] = 1
    pred[7:8, 0] = 1  # down at 3 and at 7 (both 2 from 5): the earlier; up at 4 and 8 (6 and 2 from 10)
    r = event_offsets(pred, ref, max_offset=5)
    assert r["touch_down"].tolist() == [-2] and r["lift_off"].tolist() == [-2] and r["unmatched"] == 2
    assert event_offsets(pred, ref, max_offset=1)["unmatched"] == 4
