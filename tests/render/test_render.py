"""Stick-figure rendering: the feet are drawn in the colours the contact labels say (read back from the
artists), GIF and film strip files come out, and bad requests are refused."""

import dataclasses
import json

import matplotlib
import numpy as np
import pytest
from helpers import CLIPS
from matplotlib.colors import to_rgba

import jaxcontact as jc
from jaxcontact.cli import main
from jaxcontact.render import (CONTACT_COLOR, SWING_COLOR, aligned, draw_frame, figure_of_clip, plot_contact_timelines, render_animation,
                               strip_figure, strip_frames, strip_offsets, update_frame)

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def walk():
    m = jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    return jc.encode_motion(m.replace(rotations=m.rotations[:60], translations=m.translations[:60]))


def _colour(marker):
    return tuple(np.round(marker.get_facecolor()[0], 4))


def test_foot_colours_follow_the_labels_frame_by_frame(walk):
    import matplotlib.pyplot as plt

    fig = figure_of_clip(walk, name="walk")
    c = walk.contacts.astype(int)
    assert {0, 1} <= set(c[:, 0]) and {0, 1} <= set(c[:, 1])  # both states of both legs occur
    on, off = tuple(np.round(to_rgba(CONTACT_COLOR), 4)), tuple(np.round(to_rgba(SWING_COLOR), 4))
    f = plt.figure()
    ax = f.add_subplot(projection="3d")
    arts = draw_frame(ax, [fig], 0, [np.zeros(3)])
    for t in range(len(c)):  # the animation's path: the artists of frame 0 moved to frame t
        update_frame(arts, [fig], t, [np.zeros(3)])
        for leg in range(2):
            assert _colour(arts["feet"][0][leg]) == (on if c[t, leg] else off), (t, leg)
        # the markers sit on the foot joints of that frame (plot axes: x, -z, y up)
        p = fig.positions[t, list(fig.feet[:2])]
        x, y, z = arts["feet"][0][0]._offsets3d
        np.testing.assert_allclose(np.c_[x, y, z], np.c_[p[:, 0], -p[:, 2], p[:, 1]])
    plt.close(f)
    # a figure drawn afresh at a frame agrees with the moved one
    f = plt.figure()
    fresh = draw_frame(f.add_subplot(projection="3d"), [fig], 17, [np.zeros(3)])
    assert [_colour(m) for m in fresh["feet"][0]] == [on if v else off for v in c[17]]
    plt.close(f)


def test_film_strip_feet_follow_the_labels(walk):
    import matplotlib.pyplot as plt

    fig = figure_of_clip(walk, name="walk")
    c = walk.contacts.astype(int)
    on, off = tuple(np.round(to_rgba(CONTACT_COLOR), 4)), tuple(np.round(to_rgba(SWING_COLOR), 4))
    f = strip_figure([fig])
    seen = {}
    for art in f.axes[0].collections:
        if art.get_gid():
            name, t, leg = art.get_gid().split(":")
            seen[int(t), leg] = _colour(art)
    plt.close(f)
    assert sorted({t for t, _ in seen}) == strip_frames(fig)  # a skeleton at every contact change, both feet
    for (t, leg), colour in seen.items():
        assert colour == (on if c[t, 0 if leg == "left" else 1] else off), (t, leg)


def test_aligned_figures_start_at_the_origin_and_walk_along_z():
    # a two-joint figure walking along -x from (50, 0, 20), its second joint 10 cm to its left (+z)
    t = np.arange(5.0)
    root = np.stack([50.0 - 10.0 * t, np.full(5, 90.0), np.full(5, 20.0)], axis=1)
    pos = np.stack([root, root + [0.0, 0.0, 10.0]], axis=1)
    f = aligned(jc.render.Figure(pos, (-1, 0), np.zeros((5, 2), np.int8), (0, 1, 0, 1)))
    # by hand: a half turn takes the walk to +x, a quarter turn (x → z) to +z; the left side ends at +x
    np.testing.assert_allclose(f.positions[:, 0], np.stack([np.zeros(5), np.full(5, 90.0), 10.0 * t], axis=1), atol=1e-9)
    np.testing.assert_allclose(f.positions[:, 1] - f.positions[:, 0], np.tile([10.0, 0.0, 0.0], (5, 1)), atol=1e-9)


def test_contact_timelines_refuse_bad_rows(tmp_path):
    with pytest.raises(ValueError, match="row 'a' must be \\(frames, 2\\)"):
        plot_contact_timelines(tmp_path / "t.png", [("a", np.zeros((5, 3)))])
    with pytest.raises(ValueError, match="no rows"):
        plot_contact_timelines(tmp_path / "t.png", [])
    assert plot_contact_timelines(tmp_path / "t.png", [("a", np.ones((5, 2))), ("b", np.zeros((7, 2)))]).is_file()


def test_strip_frames_by_hand():
    c = np.zeros((10, 2), np.int8)
    c[3:6, 0] = 1
    c[8:, 1] = 1
    fig = jc.render.Figure(np.zeros((10, 2, 3)), (-1, 0), c, (0, 1, 0, 1))
    assert strip_frames(fig) == [0, 3, 6, 8, 9]
    assert strip_frames(fig, every=4) == [0, 4, 8]
    with pytest.raises(ValueError, match="contacts must be \\(10, 2\\)"):
        jc.render.Figure(np.zeros((10, 2, 3)), (-1, 0), c[:9], (0, 1, 0, 1))


def _standing(travel):
    """Five frames of a hand-made figure 100 cm tall that faces +z (its left on +x, toes 15 cm ahead of the
    ankles), its root moving ``travel`` (x, z) cm in all; the left leg lifts at frame 2."""
    t = np.linspace(0.0, 1.0, 5)[:, None]
    root = np.array([0.0, 100.0, 0.0]) + t * np.array([travel[0], 0.0, travel[1]])
    local = np.array([[0, 0, 0], [10, 5, 0], [10, 0, 15], [-10, 5, 0], [-10, 0, 15]], np.float64)
    pos = root[:, None, :] * np.array([1.0, 0.0, 1.0]) + local[None]
    pos[:, 0, 1] = 100.0
    c = np.ones((5, 2), np.int8)
    c[2, 0] = 0
    return jc.render.Figure(pos, (-1, 0, 1, 0, 3), c, (1, 2, 3, 4), name="stand")


def _foot_x(f):
    """Screen x of each drawn foot marker, by (frame, leg)."""
    return {tuple(a.get_gid().split(":")[1:]): float(a.get_offsets()[:, 0].min()) for a in f.axes[0].collections if a.get_gid()}


def test_a_motion_in_place_is_spread_out_evenly_on_a_film_strip():
    import matplotlib.pyplot as plt

    # strip_offsets by hand: root x 0, 1, 2, 3, 4 (4 cm of travel, 100 cm tall, so in place); shown frames 0, 2, 4
    # go to 0, 30, 60 (0.3 heights apart): shifts 0, 28, 56 there, and the blend of their neighbours between
    fig = jc.render.Figure(np.stack([np.c_[np.arange(5.0), [0, 25, 50, 75, 100], np.zeros(5)]] * 2, axis=1), (-1, 0),
                           np.zeros((5, 2), np.int8), (0, 1, 0, 1))
    np.testing.assert_allclose(strip_offsets(fig, [0, 2, 4]), [0, 14, 28, 42, 56])
    np.testing.assert_allclose(strip_offsets(fig, [0, 2, 4], "path"), 0)
    with pytest.raises(ValueError, match="spread must be one of"):
        strip_offsets(fig, [0, 2, 4], "wide")
    walking = dataclasses.replace(fig, positions=fig.positions * np.array([30.0, 1.0, 1.0]))  # 120 cm of travel
    np.testing.assert_allclose(strip_offsets(walking, [0, 2, 4]), 0)
    np.testing.assert_allclose(strip_offsets(walking, [0, 2, 4], "even"), [0, -15, -30, -45, -60])

    # drawn: standing (drifting 4 cm backwards), the figure is turned to face +x, its left side away from the
    # viewer (z = -10 after the turn, screen x = x - 0.35 z), and the skeletons at frames 0, 2, 3, 4 (each
    # contact change, and the ends) stand 30 cm apart: the left ankle's marker at 3.5, 33.5, 63.5, 93.5
    f = strip_figure([_standing((0.0, -4.0))])
    xs = _foot_x(f)
    assert f.axes[0].get_title() == "stand (spread out evenly, not along its path)"
    plt.close(f)
    shown = ("0", "2", "3", "4")
    assert sorted(xs) == [(t, leg) for t in shown for leg in ("left", "right")]
    np.testing.assert_allclose([xs[t, "left"] for t in shown], [3.5, 33.5, 63.5, 93.5], atol=1e-6)
    np.testing.assert_allclose([xs[t, "right"] for t in shown], [-3.5, 26.5, 56.5, 86.5], atol=1e-6)
    # on its path: every skeleton on the first, and not turned (no travel to turn along), so the left ankle at
    # (10, 5, 0) and its toe at (10, 0, 15) are drawn at screen x 10 and 10 - 0.35 * 15 = 4.75
    f = strip_figure([_standing((0.0, 0.0))], spread="path")
    xs = _foot_x(f)
    assert f.axes[0].get_title() == "stand"
    plt.close(f)
    np.testing.assert_allclose([xs[t, "left"] for t in shown], 4.75, atol=1e-6)
    f = strip_figure([_standing((0.0, 150.0))])  # walking 150 cm along +z: along its path, as before
    xs = _foot_x(f)
    assert f.axes[0].get_title() == "stand"
    plt.close(f)
    np.testing.assert_allclose([xs[t, "left"] for t in shown], [3.5, 78.5, 116.0, 153.5], atol=1e-6)


def test_gif_and_strip_from_the_command_line(walk, tmp_path, capsys, monkeypatch):
    from PIL import Image

    src = str(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    short = tmp_path / "w.bvh"
    m = jc.load_bvh(src)
    jc.save_bvh(short, m.replace(rotations=m.rotations[:40], translations=m.translations[:40]))
    assert main(["render", str(short), str(short), "-o", str(tmp_path / "a.gif"), "--every", "4"]) == 0
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == 10  # 40 frames of the resampled clip, every 4th
    assert main(["render", str(short), "-o", str(tmp_path / "s.png")]) == 0
    with Image.open(tmp_path / "s.png") as im:
        assert min(im.size) > 100
    n = jc.encode_motion(jc.load_bvh(short)).num_frames
    (tmp_path / "p.json").write_text(json.dumps({"fps": 30, "left": [1] * (n - 1), "right": [0] * (n - 1)}))
    capsys.readouterr()
    assert main(["render", str(short), "-o", str(tmp_path / "b.gif"), "--contacts-from", str(tmp_path / "p.json")]) == 1
    assert f"{n - 1} frames, but the clip has {n}" in capsys.readouterr().err and not (tmp_path / "b.gif").exists()
    assert main(["render", str(short), "-o", str(tmp_path / "c.avi")]) == 2
    monkeypatch.setattr("shutil.which", lambda name: None)
    with pytest.raises(ValueError, match="MP4 needs ffmpeg"):
        render_animation(tmp_path / "d.mp4", [figure_of_clip(walk)])
    assert not (tmp_path / "d.mp4").exists()
