"""Contact labels, body-part graph, dataset adapters, split, statistics and cache."""

import numpy as np
import pytest
from helpers import CLIPS

from jaxcontact import load_bvh
from jaxcontact.core.bodyparts import body_graph, main_children
from jaxcontact.core.profiles import MOTION_PUZZLE_CMU_JOINTS, detect_profile
from jaxcontact.representation.prepare import prepare


@pytest.mark.parametrize("name,profile,joints", [
    ("dataset-1_walk_normal_001.bvh.gz", "bandai", None),
    ("neutral_01_000.bvh.gz", "cmu", None),
    ("neutral_01_000.bvh.gz", "cmu", MOTION_PUZZLE_CMU_JOINTS),
    ("Neutral_FW_first300.bvh.gz", "100style", None),
])
def test_body_graph(name, profile, joints):
    m = load_bvh(CLIPS / name)
    prof = detect_profile(m.skeleton)
    assert prof.name == profile
    skel = prepare(m, prof, joints=joints).skeleton
    g = body_graph(skel, prof)
    assert len(g.mids) == 10 and len(g.part_mids) == 5
    assert set(g.joint_part) == {0, 1, 2, 3, 4}
    covered = set().union(*map(set, g.mids))
    assert covered == set(range(len(skel.names)))
    np.testing.assert_allclose(g.joint_to_mid().sum(0), 1)
    names = lambda js: [skel.names[j] for j in js]  # noqa: E731
    assert skel.names[g.chains[0][-1]] == prof.feet[0][1] and skel.names[g.chains[1][-1]] == prof.feet[1][1]
    assert prof.hands[0] in names(g.chains[3]) and prof.hands[1] in names(g.chains[4])
    assert names(g.chains[2])[-1] == prof.head
    mc = main_children(skel, g)
    assert skel.names[mc[0]] in ("Spine", "LowerBack", "Chest")
    if joints is not None:  # Motion Puzzle's published grouping of its 21-joint CMU skeleton
        assert names(g.mids[0]) == ["Hips", "LeftUpLeg", "LeftLeg"]
        assert names(g.mids[4]) == ["Hips", "Spine", "Spine1"]
        assert names(g.mids[5]) == ["Spine1", "Neck1", "Head"]
        assert names(g.mids[6]) == ["Spine1", "LeftArm", "LeftForeArm"]
        assert names(g.mids[9]) == ["RightForeArm", "RightHand", "RightHandIndex1"]
        assert len(skel.names) == 21


def test_unknown_skeleton_error():
    m = load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    from jaxcontact import Skeleton

    renamed = Skeleton(tuple(n + "_x" for n in m.skeleton.names), m.skeleton.parents, m.skeleton.offsets)
    with pytest.raises(ValueError, match=r"clip.bvh: the legs cannot be mapped: \['thigh_l'"):
        detect_profile(renamed, "clip.bvh")
