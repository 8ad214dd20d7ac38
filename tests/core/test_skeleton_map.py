"""Reading any skeleton: joint names by family and hierarchy, the unit from the leg, retargeting onto the
model's skeleton and back. References: positions from the independent BVH reader (``bvh_reference``, float64
FK of the file text), offsets summed by hand, hand-worked names."""

import numpy as np
import pytest

import bvh_reference
from helpers import CLIPS

from jaxcontact import load_bvh, save_bvh
from jaxcontact.core.skeleton import Skeleton
from jaxcontact.core.skeleton_map import SkeletonError, match_skeleton, normalise_name

CMU = CLIPS / "angry_13_000.bvh.gz"  # Xia on the CMU skeleton, CMU units, 120 fps
STYLE100 = CLIPS / "Neutral_FW_first300.bvh.gz"  # 100STYLE, cm, 60 fps
BANDAI = CLIPS / "dataset-1_walk_normal_001.bvh.gz"


def renamed(motion, rename):
    s = motion.skeleton
    return motion.replace(skeleton=Skeleton(tuple(rename(n) for n in s.names), s.parents, s.offsets, s.end_sites))


@pytest.mark.parametrize("name,want", [
    ("UpperLeg_L", ("l", "upperleg")), ("LeftUpperLeg", ("l", "upperleg")), ("l_upper_leg", ("l", "upperleg")),
    ("mixamorig:LeftUpLeg", ("l", "upleg")), ("RightToeBase", ("r", "toebase")), ("LHipJoint", ("l", "hipjoint")),
    ("left_foot", ("l", "foot")), ("Spine1", (None, "spine1")), ("Armature|Hips", (None, "hips")), ("Toes_R", ("r", "toes")),
])
def test_names_are_normalised(name, want):
    assert normalise_name(name) == want


def test_each_family_and_its_traps():
    b = match_skeleton(load_bvh(BANDAI).skeleton)
    assert b.family == "bandai" and b.unit == "cm" and b.leftover == ("joint_Root",)
    s = match_skeleton(load_bvh(STYLE100).skeleton).mapping
    # 100STYLE: LeftShoulder is the upper arm, LeftCollar the clavicle, LeftHip the thigh
    assert (s["upper_arm_l"], s["clavicle_l"], s["thigh_l"], s["foot_l"]) == ("LeftShoulder", "LeftCollar", "LeftHip", "LeftAnkle")
    c = match_skeleton(load_bvh(CMU).skeleton)
    # CMU: LeftShoulder is the clavicle; the chest is where both clavicles hang (Spine1)
    assert (c.mapping["clavicle_l"], c.mapping["upper_arm_l"], c.mapping["chest"]) == ("LeftShoulder", "LeftArm", "Spine1")
    assert {"LHipJoint", "Neck1", "LThumb"} <= set(c.leftover)
    # SMPL: left_foot is the toe and left_ankle the foot; metres
    names = ("pelvis", "left_hip", "left_knee", "left_ankle", "left_foot", "right_hip", "right_knee", "right_ankle",
             "right_foot", "spine1", "spine2", "spine3", "neck", "head", "left_collar", "left_shoulder", "left_elbow",
             "left_wrist", "right_collar", "right_shoulder", "right_elbow", "right_wrist")
    parents = (-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 12, 11, 14, 15, 16, 11, 18, 19, 20)
    off = np.array([[0, 0.9, 0], [0.06, -0.09, 0], [0, -0.38, 0], [0, -0.40, 0], [0, -0.06, 0.12], [-0.06, -0.09, 0],
                    [0, -0.38, 0], [0, -0.40, 0], [0, -0.06, 0.12], [0, 0.1, 0], [0, 0.13, 0], [0, 0.06, 0], [0, 0.2, 0],
                    [0, 0.09, 0], [0.08, 0.1, 0], [0.1, 0.02, 0], [0.26, 0, 0], [0.25, 0, 0], [-0.08, 0.1, 0],
                    [-0.1, 0.02, 0], [-0.26, 0, 0], [-0.25, 0, 0]])
    m = match_skeleton(Skeleton(names, parents, off))
    assert m.family == "smpl" and (m.mapping["toe_l"], m.mapping["foot_l"], m.mapping["hand_r"]) == ("left_foot", "left_ankle", "right_wrist")
    assert m.unit == "m" and m.leg_length == pytest.approx(0.78)  # 0.38 + 0.40, by hand


def test_mixamo_names_with_and_without_the_prefix():
    m = load_bvh(CMU)
    to_mixamo = {"LowerBack": "Spine", "Spine": "Spine1", "Spine1": "Spine2"}
    for prefix in ("mixamorig:", ""):
        got = match_skeleton(renamed(m, lambda n: prefix + to_mixamo.get(n, n)).skeleton).mapping
        assert got["thigh_r"] == prefix + "RightUpLeg" and got["toe_l"] == prefix + "LeftToeBase"
        assert got["chest"] == prefix + "Spine2" and got["clavicle_r"] == prefix + "RightShoulder"


def test_units_come_from_the_leg_and_a_centimetre_copy_gets_the_same_labels(tmp_path, mocap):
    from jaxcontact.representation.clip import encode_motion

    m = load_bvh(mocap / "xia-cmu" / "neutral_01_000.bvh")  # a walk
    # the leg by hand from the file's offsets: LeftLeg (the thigh's length) + LeftFoot (the shin's)
    off = np.asarray(m.skeleton.offsets, np.float64)
    leg = np.mean([np.linalg.norm(off[m.skeleton.index(f"{s}Leg")]) + np.linalg.norm(off[m.skeleton.index(f"{s}Foot")])
                   for s in ("Left", "Right")])
    got = match_skeleton(m.skeleton)
    assert got.unit == "cmu" and got.scale == 5.644 and got.leg_length == pytest.approx(leg, rel=1e-6)
    cm = m.replace(skeleton=Skeleton(m.skeleton.names, m.skeleton.parents, off * 5.644,
                                     tuple((j, tuple(v * 5.644 for v in o)) for j, o in m.skeleton.end_sites)),
                   translations=np.asarray(m.translations) * 5.644)
    save_bvh(tmp_path / "cm.bvh", cm)
    cm = load_bvh(tmp_path / "cm.bvh")
    assert match_skeleton(cm.skeleton).unit == "cm"
    a, b = encode_motion(m), encode_motion(cm)
    np.testing.assert_array_equal(a.contacts, b.contacts)
    assert 0.45 < a.contacts.mean() < 0.75  # a walk's stance share (read as cm: 0.33, a floating figure)
    # given units override; a leg no unit reads as an adult's is refused with the readings
    assert match_skeleton(cm.skeleton, units="m").scale == 100.0
    tiny = Skeleton(m.skeleton.names, m.skeleton.parents, off * 0.01)
    with pytest.raises(SkeletonError, match="cannot tell the length unit.*--units"):
        match_skeleton(tiny)


def test_a_leg_that_cannot_be_mapped_is_named_and_a_map_mends_it(tmp_path):
    from jaxcontact.cli import main

    m = renamed(load_bvh(CMU), lambda n: "Knee_L" if n == "LeftLeg" else n)
    with pytest.raises(SkeletonError, match=r"the legs cannot be mapped: \['shin_l'\]"):
        match_skeleton(m.skeleton, source="clip.bvh")
    assert match_skeleton(m.skeleton, mapping={"shin_l": "Knee_L"}).mapping["shin_l"] == "Knee_L"
    save_bvh(tmp_path / "knee.bvh", m)
    assert main(["skeleton", str(tmp_path / "knee.bvh")]) == 2
    (tmp_path / "map.json").write_text('{"shin_l": "Knee_L"}')
    assert main(["skeleton", str(tmp_path / "knee.bvh"), "--skeleton-map", str(tmp_path / "map.json")]) == 0
    (tmp_path / "bad.json").write_text('{"knee": "Knee_L"}')
    assert main(["skeleton", str(tmp_path / "knee.bvh"), "--skeleton-map", str(tmp_path / "bad.json")]) == 2


def _reference_positions(path, scale):
    text = bvh_reference.read_text(path)
    names = bvh_reference.parse(text)[0]
    return names, bvh_reference.fk(text) * scale


def test_retargeting_keeps_every_bone_direction_and_comes_back_unchanged():
    import jaxcontact.manifold as M
    from jaxcontact.representation.retarget import retarget

    model = M.load().skeleton
    mm = match_skeleton(model)
    # a Bandai file onto the Bandai model and back: its own motion (reader's positions, cm)
    names, ref = _reference_positions(BANDAI, 1.0)
    r = retarget(load_bvh(BANDAI), model, mm)
    back = r.back(r.onto, lock_feet=False).global_positions()
    assert np.abs(back - ref[:, [names.index(n) for n in r.original.skeleton.names]]).max() < 0.01
    # a CMU file (120 fps, CMU units): at 30 fps every model bone points where the file's bone does
    names, ref = _reference_positions(CMU, 5.644)
    r = retarget(load_bvh(CMU), model, mm)
    mp = r.match.mapping
    P = r.onto.global_positions()
    at30 = ref[::4]
    pairs = [("thigh_l", "shin_l"), ("shin_r", "foot_r"), ("foot_l", "toe_l"), ("upper_arm_r", "forearm_r"),
             ("forearm_l", "hand_l"), ("spine", "chest"), ("chest", "head")]
    mnames = dict(mm.joints)
    for a, b in pairs:
        u = at30[:, names.index(mp[b])] - at30[:, names.index(mp[a])]
        v = P[:, model.names.index(mnames[b])] - P[:, model.names.index(mnames[a])]
        cos = (u * v).sum(-1) / np.linalg.norm(u, axis=-1) / np.linalg.norm(v, axis=-1)
        assert cos.min() > 0.9999, (a, b, cos.min())
    assert r.onto.num_frames == len(at30) and abs(r.onto.fps - 30) < 1e-6
    # and back at the file's own rate, joints and units: the file's motion
    out = r.back(r.onto, lock_feet=False)
    assert out.skeleton.names == r.original.skeleton.names and out.channels == r.original.channels
    assert out.num_frames == r.original.num_frames and abs(out.fps - r.original.fps) < 1e-9
    assert np.abs(out.global_positions() * 5.644 - ref).max() < 0.01


def test_retargeting_jits_vmaps_and_differentiates():
    """One compiled program, vmapped over two clips and differentiated: both rows equal the rotations
    :func:`retarget` wrote for the same frames, and the gradient in the positions is finite and non-zero."""
    import jax
    import jax.numpy as jnp

    import jaxcontact.manifold as M
    from jaxcontact.representation.prepare import resample
    from jaxcontact.representation.retarget import onto_model_rotations, retarget

    model = M.load().skeleton
    r = retarget(load_bvh(STYLE100), model, match_skeleton(model))
    gq, gp = (jnp.asarray(x[:8]) for x in resample(r.prepared, 30.0).global_transforms())

    def loss(p):
        q, _ = jax.vmap(onto_model_rotations, in_axes=(None, 0, 0))(r.plan, jnp.stack([gq, gq]), p)
        return jnp.sum(q[..., 1:] ** 2), q

    (_, q), g = jax.jit(jax.value_and_grad(loss, has_aux=True))(jnp.stack([gp, gp]))
    for row in np.asarray(q):
        np.testing.assert_allclose(row, np.asarray(r.onto.rotations)[:8], atol=1e-5)
    assert bool(jnp.all(jnp.isfinite(g))) and float(jnp.abs(g).max()) > 0


def test_project_motion_writes_on_the_files_own_rig():
    """A 100STYLE clip (60 fps, 23 joints, Y-X-Z channels) through the Bandai-Namco manifold: the output has
    the file's joints, offsets, channels and frame rate, and its path stays near the file's."""
    import jaxcontact as jc
    from jaxcontact.representation.clip import encode_motion

    m = load_bvh(STYLE100)
    out = jc.project_motion(m)
    assert out.skeleton.names == m.skeleton.names and out.channels == m.channels
    np.testing.assert_allclose(np.asarray(out.skeleton.offsets), np.asarray(m.skeleton.offsets), atol=1e-4)
    assert out.num_frames == m.num_frames and abs(out.fps - m.fps) < 1e-9
    a, b = encode_motion(m), encode_motion(out)
    d = np.linalg.norm(a.encoded.root_pos[:, [0, 2]] - b.encoded.root_pos[:, [0, 2]], axis=-1)
    assert np.isfinite(out.global_positions()).all() and d.max() < 15.0
