"""Stick-figure rendering: the feet are drawn in the colours the contact labels say (read back from the
artists), GIF and film strip files come out, and bad requests are refused."""

import json

import matplotlib
import numpy as np
import pytest
from helpers import CLIPS
from matplotlib.colors import to_rgba

import jaxcontact as jc
from jaxcontact.cli import main
from jaxcontact.render import CONTACT_COLOR, SWING_COLOR, draw_frame, figure_of_clip, render_animation, strip_frames, update_frame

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


def test_strip_frames_by_hand():
    c = np.zeros((10, 2), np.int8)
    c[3:6, 0] = 1
    c[8:, 1] = 1
    fig = jc.render.Figure(np.zeros((10, 2, 3)), (-1, 0), c, (0, 1, 0, 1))
    assert strip_frames(fig) == [0, 3, 6, 8, 9]
    assert strip_frames(fig, every=4) == [0, 4, 8]
    with pytest.raises(ValueError, match="contacts must be \\(10, 2\\)"):
        jc.render.Figure(np.zeros((10, 2, 3)), (-1, 0), c[:9], (0, 1, 0, 1))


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
