"""The one home of the inference rules' behaviour: :class:`~jaxcontact.InferenceRules` (validation, static
under ``jit``, the paper's), the velocity reconstruction's drift gain against hand-worked drift, and a model's
rules stored in its file and used by its functions."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS

import jaxcontact as jc
from jaxcontact import InferenceRules, load_bvh
from jaxcontact.representation.clip import encode_motion


def test_inference_rules():
    paper = InferenceRules.paper()
    assert (paper.drift_gain, paper.trajectory_dial, paper.contact_dial, paper.mode) == (0.0, "code", "code", "velocity")
    assert paper.departures() == []
    bundled = paper.replace(drift_gain=0.1, trajectory_dial="path", contact_dial="timing", mode=None)
    assert bundled.mode == "velocity" and len(bundled.departures()) == 3
    assert hash(bundled) == hash(InferenceRules(0.1, "path", "timing")) and bundled != paper
    for bad in (dict(drift_gain=float("nan")), dict(drift_gain=1.5), dict(drift_gain=True), dict(contact_dial="z"),
                dict(mode="euler"), dict(slow_frames=30), dict(slow_frames=0)):
        with pytest.raises(ValueError):
            InferenceRules(**bad)
    # static: no leaves, and a jit argument as it is (one program for equal rules)
    assert jax.tree_util.tree_leaves(bundled) == []
    traced = []

    @jax.jit
    def f(x, rules):
        traced.append(1)
        return x * rules.drift_gain

    assert float(f(2.0, bundled)) == pytest.approx(0.2)
    f(3.0, InferenceRules(0.1, "path", "timing"))
    assert len(traced) == 1


def test_velocity_drift_gain_bounds_the_drift_of_biased_velocities():
    from jaxcontact.representation.reconstruct import decode

    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    enc, skel = clip.encoded, clip.motion.skeleton
    f = np.asarray(enc.features)
    F = f.shape[0]

    def positions(features, k):
        _, _, gp = decode(features, enc.hip, skel.offsets, np.asarray(enc.root_pos)[0], np.asarray(enc.root_yaw)[0],
                          parents=skel.parents, main_child=tuple(clip.main_children()), rules=InferenceRules(drift_gain=k))
        return np.asarray(gp)

    def root_y(features, k):
        return positions(features, k)[:, 0, 1]

    exact = root_y(f, 0.0)
    # exact velocities: any gain reconstructs the same motion
    np.testing.assert_allclose(root_y(f, 0.2), exact, atol=1e-3)
    biased = f.copy()
    biased[..., 4] += 0.3  # every joint rises 0.3 cm per frame too fast
    # the paper's rule integrates the bias: 0.3 cm × t
    np.testing.assert_allclose(root_y(biased, 0.0) - exact, 0.3 * np.arange(F), atol=1e-2)
    # with k = 0.2 the error e_{t+1} = (1 − k)(e_t + b) settles at (1 − k) b / k = 1.2 cm
    err = root_y(biased, 0.2) - exact
    assert np.all(err <= 1.2 + 1e-3) and abs(err[-1] - 1.2) < 1e-2
    # every joint: the same vertical offset, 1.2 cm at the end, and nothing else moves (bone lengths kept)
    off = positions(biased, 0.2) - positions(f, 0.2)
    np.testing.assert_allclose(off[-1, :, 1], 1.2, atol=2e-2)
    np.testing.assert_allclose(off[..., [0, 2]], 0.0, atol=2e-2)
    # a bias on one foot's forward velocity only: the foot is pulled back to its predicted place by k = 0.3
    # (error ≤ (1 − k) b / k = 2.33 cm), while k = 0 lets it run away by 0.5 cm × t (bone lengths then drag it)
    foot = clip.joint_index().feet[1]
    one = f.copy()
    one[:, foot, 5] += 0.5
    far = np.linalg.norm(positions(one, 0.0)[:, foot] - positions(f, 0.0)[:, foot], axis=-1)
    near = np.linalg.norm(positions(one, 0.3)[:, foot] - positions(f, 0.3)[:, foot], axis=-1)
    assert near.max() <= 0.7 * 0.5 / 0.3 + 1e-2 and far[-1] > 5 * near.max()


def test_a_models_rules_are_stored_in_its_file_and_used_by_its_functions(tmp_path):
    """The bundled manifold saved with drift gain 0.2 reads back with it, and its ``animate`` then equals
    ``animate`` of the bundled one told those rules, and differs from its own (0.05); a generator keeps its
    manifold's reconstruction equal to its own rules."""
    m = jc.load_manifold()
    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"), m.profile)
    x, h = jnp.asarray(clip.features[:64]), jnp.asarray(clip.hip[:64])
    m.with_rules(m.rules.replace(drift_gain=0.2)).save(tmp_path / "k.msgpack")
    back = jc.load_manifold(tmp_path / "k.msgpack")
    assert back.rules == m.rules.replace(drift_gain=0.2) and m.rules.drift_gain == 0.05
    np.testing.assert_allclose(np.asarray(back.animate(x, h)), np.asarray(m.animate(x, h, rules=back.rules)), atol=1e-4)
    decoded = jc.manifold.decode(m, jc.manifold.encode(m, x, h)[0], h)  # imperfect velocities: the gain shows
    assert np.abs(np.asarray(back.animate(decoded, h)) - np.asarray(m.animate(decoded, h))).max() > 1e-3
    with pytest.raises(ValueError, match="drift_gain must be in"):
        m.rules.replace(drift_gain=1.5)
    with pytest.raises(TypeError, match="rules must be an InferenceRules, got dict"):
        m.with_rules({"drift_gain": 0.2})
    t = jc.load_transfer()
    assert t.rules.drift_gain == t.manifold.rules.drift_gain == 0.1
    k0 = t.with_rules(InferenceRules.paper())
    assert k0.manifold.rules.reconstruction() == InferenceRules.paper().reconstruction()


def test_records_cards_and_the_command_lines_flags_read_the_rules_fields():
    """A record's rules (a result file's keys) read back; a card's held-out rules are compared field by field
    (a dial the card leaves out is the paper's, a gain it leaves out unchecked); each command's rule flags carry
    their field's choices and refuse what the field refuses, with the flag's name."""
    from jaxcontact.cli import build_parser
    from jaxcontact.cli.rules import rule_flags
    from jaxcontact.core.rules import RUN_RULES
    from jaxcontact.io.bundles import card_rule_mismatches

    r = InferenceRules.from_record({"drift_gain": 0.1, "contact_dial": "timing", "pairs": 256, "style": {}})
    assert r == InferenceRules(drift_gain=0.1, contact_dial="timing")
    assert r.describe() == "drift gain k = 0.1; trajectory dial code, contact dial timing"
    assert InferenceRules(mode="position", style_dial="gait").describe() == (
        "drift gain k = 0; trajectory dial code, contact dial code, style dial gait; position reconstruction")
    card = {"held_out": {"drift_gain": 0.05, "trajectory_dial": "path"}}
    assert card_rule_mismatches(card, {"drift_gain": 0.05, "trajectory_dial": "path", "contact_dial": "code"}) == []
    assert card_rule_mismatches(card, {"drift_gain": 0.1, "contact_dial": "gait"}) == [
        ("drift_gain", 0.05, 0.1), ("contact_dial", "code", "gait")]
    assert card_rule_mismatches({}, {"drift_gain": 0.3, "trajectory_dial": "code"}) == []
    p = build_parser()
    for command, extra in (("transfer", ["--content", "a", "--style", "b", "-o", "o.bvh"]), ("project", ["a", "-o", "o"])):
        kind = "transfer" if command == "transfer" else "manifold"
        given = {"drift_gain": ["0.25"], "mode": ["position"], "trajectory_dial": ["path"], "contact_dial": ["gait"],
                 "style_dial": ["gait"], "content_detail": ["0.5"], "style_limbs": ["walking"],
                 "detail_legs": ["slow"]}
        argv = [command, *extra] + [x for n in RUN_RULES[kind] for x in [InferenceRules.flags()[n], *given[n]]]
        args = p.parse_args(argv)
        got = rule_flags(args)
        assert set(got) == set(RUN_RULES[kind]) and InferenceRules(**got).departures()
        with pytest.raises(jc.cli.UsageError, match="^--drift-gain must be in \\[0, 1\\], got 1.5$"):
            rule_flags(p.parse_args([command, *extra, "--drift-gain", "1.5"]))
        if kind == "transfer":
            with pytest.raises(jc.cli.UsageError, match="^--content-detail must be in \\[0, 1\\], got -0.5$"):
                rule_flags(p.parse_args([command, *extra, "--content-detail", "-0.5"]))
        with pytest.raises(jc.cli.UsageError, match="--paper-rules sets --drift-gain itself"):
            rule_flags(p.parse_args([command, *extra, "--drift-gain", "0", "--paper-rules"]))
    with pytest.raises(SystemExit):  # argparse refuses a dial the field does not have
        p.parse_args(["transfer", "--content", "a", "--style", "b", "-o", "o", "--contact-dial", "z"])
