"""``jaxcontact demo`` on short cuts of the bundled clips: every file the page refers to exists and is what it
says, the BVH files are on the content's whole skeleton, and the numbers shown are the ones a reader can
recompute from the written files."""

import html
import json
from html.parser import HTMLParser

import numpy as np
import pytest
from helpers import CLIPS, ROOT
from PIL import Image

from jaxcontact import load_bvh
from jaxcontact.cli import main
from jaxcontact.cli.motion import load_clip
from jaxcontact.demo import DEMO_CLIPS, write_index
from jaxcontact.metrics import contact_precision_recall

KEYS = {*(f"style_{s}" for s in ("elderly", "feminine", "exhausted", "active", "masculine", "youthful")),
        "style_exhausted_locked", *(f"dial_{d}_{w}" for d in ("style", "contact", "trajectory")
                                                               for w in ("0", "0.5", "1")),
        "speed_1.5", "hip_swap", "switch_legs", "projection"}


class Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.links = [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.images.append(a["src"])
        if tag == "a":
            self.links.append(a["href"])


pytestmark = pytest.mark.xdist_group("demo")  # one worker runs the demo once for the tests that read it


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "d"
    rc = main(["--no-compile-cache", "demo", "--out", str(out), "--seconds", "2.2", "--every", "33"])
    assert rc == 0
    return out, json.loads((out / "demo.json").read_text())


def test_the_page_refers_to_files_that_exist(demo):
    out, manifest = demo
    page = Links()
    page.feed((out / "index.html").read_text())
    assert {i["key"] for i in manifest["items"]} == KEYS
    # one animation per item, the two film strips and the timeline; one BVH link per item
    assert len(page.images) == len(KEYS) + 3 and len(page.links) == len(KEYS)
    for ref in page.images + page.links:
        assert not ref.startswith(("/", "http")) and (out / ref).is_file(), ref
    frames = 66  # 2.2 s at 30 fps
    for it in manifest["items"]:
        gif = Image.open(out / it["gif"])
        assert gif.format == "GIF" and gif.n_frames == -(-frames // 33), it["gif"]  # every 33rd frame
    for png in manifest["strips"] + [manifest["timeline"]]:
        assert Image.open(out / png).format == "PNG"
    # the bundled generator's departures from the paper, read from its configuration and card, are named
    assert manifest["generator_departures"] == [
        "the hip head predicts a correction to the hip signal the trajectory code was made from (the paper's head "
        "predicts the whole signal)", "the style loss term is weighted 0.5 for 3,000 steps, then 100 for 1,600 steps, then 300 for 800 steps (the paper: 0.5)",
        "the trajectory weight moves the slow part of the output's hip signal (its 31-frame moving average) from the "
        "content's own towards the trajectory motion's, the codes staying the content's (the paper interpolates the "
        "trajectory code z_tj)",
        "the contact weight moves the rest of the output's hip signal (what its 31-frame moving average leaves: each "
        "step's surge, sway and turn) from the content's towards the contact motion's, the two registered in time by "
        "their gait phase and blended in step, so that the steps fall between the two motions' times, the codes and "
        "the path staying the content's (the paper interpolates the contact-timing code z_ct)"]
    # the generator's outputs by the rules its file carries, the manifold's items by the manifold's own
    files = {who: json.loads((ROOT / "jaxcontact" / "data" / "models" / f"{who}_bandai.json").read_text())["settings"]["rules"]
             for who in ("transfer", "manifold")}
    assert manifest["rules"] == {"generator": files["transfer"], "manifold": files["manifold"]}
    assert ("the generator's outputs by the rules its file carries (drift gain k = 0.1; trajectory dial anchored, "
            "contact dial timing), the manifold's own items by its own (drift gain k = 0.05; "
            "trajectory dial code, contact dial code)") in html.unescape((out / "index.html").read_text())
    text = html.unescape((out / "index.html").read_text())
    assert all(d in text for d in manifest["generator_departures"])


def test_written_motions_are_on_the_inputs_skeleton_and_the_metrics_are_theirs(demo):
    out, manifest = demo
    items = {i["key"]: i for i in manifest["items"]}
    content = load_bvh(CLIPS / f"{DEMO_CLIPS['content']}.bvh.gz")
    for it in items.values():
        m = load_bvh(out / it["bvh"])
        assert m.skeleton.names == content.skeleton.names and abs(m.fps - 30.0) < 1e-3  # joint_Root kept
    # the contact numbers on the page are the written file's labels against the content's, event by event
    c = load_clip(CLIPS / f"{DEMO_CLIPS['content']}.bvh.gz")
    for key in ("style_elderly", "dial_style_0", "dial_trajectory_1"):
        w = load_clip(out / items[key]["bvh"])
        F = min(w.num_frames, 66)
        want = contact_precision_recall([w.contacts[:F]], [c.contacts[:F]])
        got = items[key]["metrics"]["contacts vs content (P / R)"]
        np.testing.assert_allclose(got, [want.precision, want.recall], atol=1e-3)
    # all dials at 0 gives the content back; the styled walk is classified as its style
    assert min(items["dial_style_0"]["metrics"]["contacts vs content (P / R)"]) >= 0.85
    assert items["style_feminine"]["metrics"]["classified as"] == "feminine"
    # beside the verdict, the visible style: the written output's shift from the content towards its style, by the
    # bundled directions (recomputed here from the written file and the content's cut)
    from jaxcontact.evaluation import style as vs

    from jaxcontact import encode_motion

    axes = vs.load_axes()
    for s in ("elderly", "youthful"):
        w = load_clip(out / items[f"style_{s}"]["bvh"])
        cut = encode_motion(load_bvh(CLIPS / f"{DEMO_CLIPS['content']}.bvh.gz").frames(0, w.num_frames))  # the demo's cut
        want = vs.shift(axes, s, vs.descriptor(w.features), vs.descriptor(cut.features))
        # shown to 2 decimals (0.005), the written file's rounding of the channels besides
        assert items[f"style_{s}"]["metrics"][f"visible style (towards {s}; a real take 1)"] == pytest.approx(want, abs=0.0055)
    # the locked output differs from the plain one in the legs only, and the Fv shown are the written files'
    # on the content's floor: lower with the lock on this cut (0.321 → 0.293 when written)
    from jaxcontact.metrics import foot_skating
    from jaxcontact.representation.clip import encode_motion

    plain, locked = (load_clip(out / items[k]["bvh"]) for k in ("style_exhausted", "style_exhausted_locked"))
    legs = [plain.motion.skeleton.names.index(f"{b}_{s}") for s in "LR" for b in ("UpperLeg", "LowerLeg", "Foot")]
    rest = [j for j in range(plain.motion.num_joints) if j not in legs]
    np.testing.assert_allclose(locked.motion.rotations[:, rest], plain.motion.rotations[:, rest], atol=1e-6)
    feet = list(plain.joint_index().feet)
    cm = load_bvh(CLIPS / f"{DEMO_CLIPS['content']}.bvh.gz")
    cut = cm.replace(rotations=cm.rotations[:66], translations=cm.translations[:66])  # the demo's 2.2 s cut
    floor = float(encode_motion(cut, "bandai").encoded.floor)  # the content's: the outputs are placed on its floor
    fv = lambda cl: foot_skating(np.asarray(cl.positions)[:, feet] - [0.0, floor, 0.0])  # noqa: E731
    shown = items["style_exhausted_locked"]["metrics"]["foot skating Fv (content, without the lock, locked)"]
    np.testing.assert_allclose(shown[1:], [fv(plain), fv(locked)], atol=1e-3)
    assert np.abs(locked.motion.rotations[:, legs] - plain.motion.rotations[:, legs]).max() > 1e-3
    assert shown[2] < shown[1]
    # the sped-up walk travels about 1.5 times as far
    assert abs(items["speed_1.5"]["metrics"]["distance / input's"] - 1.5) < 0.15


def test_index_escapes_what_it_shows(tmp_path):
    manifest = {"items": [{"key": "a", "title": "<b>x</b>", "description": "d & e", "bvh": "bvh/a.bvh",
                           "gif": "gif/a.gif", "inputs": ["content"], "metrics": {"P < R": [0.5, 0.25]},
                           "group": "g"}],
                "strips": [], "timeline": "timeline.png"}
    text = write_index(tmp_path, manifest).read_text()
    assert "<b>x</b>" not in text and "&lt;b&gt;x&lt;/b&gt;" in text and "d &amp; e" in text
    assert "P &lt; R" in text and "0.5 / 0.25" in text


def test_demo_refuses_bad_arguments(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["demo", "--out", str(f)]) == 1  # a file, not a folder
    assert main(["demo", "--out", str(tmp_path / "d"), "--every", "0"]) == 2
    assert main(["demo", "--out", str(tmp_path / "d"), "--seconds", "1"]) == 1  # shorter than the 2 s window
    assert not (tmp_path / "d").exists() or not any((tmp_path / "d").iterdir())
