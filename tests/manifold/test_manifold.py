"""The CVAE manifold: shapes, variants, KL, training smoke run, round trip, storage."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS, tree_allclose

from jaxcontact import datasets as D
from jaxcontact import manifold
from jaxcontact.manifold import CONFIGS as PRESETS
from jaxcontact.manifold import load as load_manifold
from jaxcontact.manifold import per_joint, train_manifold


@pytest.fixture(scope="module")
def fixture_dataset(tmp_path_factory):
    src = D.discover([CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"])
    return D.build_dataset(sources=src, config=PRESETS["tiny"].data, cache=tmp_path_factory.mktemp("cache"))


project = jax.jit(manifold.project)  # one compiled program for every model of the same configuration


def rec_error(model, ds):
    b = ds.batch(ds.window_ids("all"))
    proj = np.asarray(project(model, b["features"], b["hip"])).reshape(b["features"].shape)
    return float(np.mean(np.abs(proj - b["features"]) / ds.stats.feature_std))


def test_training_improves_round_trip_and_storage(fixture_dataset, tmp_path):
    ds = fixture_dataset
    cfg = PRESETS["tiny"]
    after = train_manifold(ds, tmp_path / "b", dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, steps=60)))
    assert after.info["last_metrics"]["compiled_step_variants"] == 1
    # the parameters training started from (the loop initialises with fold_in(PRNGKey(seed), 10**6))
    start = manifold.model.init_params(cfg.model, 21, jax.random.fold_in(jax.random.PRNGKey(cfg.train.seed), 10**6))
    before = dataclasses.replace(after, params=start)
    e0, e1 = rec_error(before, ds), rec_error(after, ds)
    assert e1 < 0.8 * e0, (e0, e1)
    # the workdir and a bundled file (float32 and bfloat16) load back to the same model
    from_dir = load_manifold(tmp_path / "b")
    b = ds.batch([0, 1])
    ref = np.asarray(project(after, b["features"], b["hip"]))
    tree_allclose(from_dir.params, after.params)
    after.save(tmp_path / "m.msgpack")
    tree_allclose(load_manifold(tmp_path / "m.msgpack").params, after.params)
    after.save(tmp_path / "h.msgpack", dtype="bfloat16")
    half = np.asarray(project(load_manifold(tmp_path / "h.msgpack"), b["features"], b["hip"]))
    assert np.abs(half - ref).max() < 0.05 * np.abs(ref).max()
    # clips of any length go through overlapping training-length windows
    sl = ds.clip_slice(0)
    feats, hip = np.asarray(ds.features[sl]), np.asarray(ds.hip[sl])
    proj = after.project_clip(feats, hip)
    assert proj.shape == (len(feats), 12 * 21) and np.all(np.isfinite(proj))
    smp = after.sample_clip(hip[:50], 3, jax.random.PRNGKey(0))
    assert smp.shape == (3, 50, 12 * 21)
    gp = after.animate(jnp.asarray(smp), jnp.broadcast_to(hip[:50], (3, 50, 3)))
    assert gp.shape == (3, 50, 21, 3) and np.all(np.isfinite(np.asarray(gp)))
    after.save(tmp_path / "k.msgpack")  # (a model's rules stored with it: tests/test_rules.py)
    with pytest.raises(ValueError, match="step applies to training workdirs"):
        load_manifold(tmp_path / "k.msgpack", step=25)
    with pytest.raises(FileNotFoundError, match="no checkpoint of step 7"):
        load_manifold(tmp_path / "b", step=7)


def test_bundled_manifold_follows_the_hip_of_a_walk():
    """The default manifold: motions sampled for a bundled walk's hip step when the walk steps."""
    from jaxcontact import load_bvh
    from jaxcontact.metrics import contact_precision_recall
    from jaxcontact.representation.clip import encode_motion
    from jaxcontact.representation.contacts import feature_contacts, foot_contacts

    model = load_manifold()  # the bundled default
    assert model.info["licence"].startswith("CC BY-NC 4.0")
    clip = encode_motion(load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"))
    hip, ref = clip.encoded.hip, clip.contacts.astype(bool)
    feet = clip.joint_index().feet
    n = 4
    # training-length windows, velocity-based reconstruction (as the held-out evaluation)
    pred, refs = [], []
    sample = jax.jit(manifold.sample, static_argnums=2)
    for s in (0, 64, 128):
        smp = sample(model, hip[s : s + 64], n, jax.random.PRNGKey(s))
        gp = np.asarray(model.animate(smp, jnp.broadcast_to(hip[s : s + 64], (n, 64, 3))))
        pred += list(np.asarray(foot_contacts(gp, feet)))
        refs += [ref[s : s + 64]] * n
        # different z, different motions (not a collapsed decoder)
        assert np.linalg.norm(gp[0] - gp[1], axis=-1).mean() > 1.0
    c = contact_precision_recall(pred, refs)
    assert c.precision > 0.6 and c.recall > 0.6, (c.precision, c.recall)
    # the whole clip through cross-faded windows, judged on the decoded features
    feats = model.sample_clip(hip, n, jax.random.PRNGKey(0))
    c = contact_precision_recall(list(np.asarray(feature_contacts(per_joint(model, feats), feet))), [ref] * n)
    assert c.precision > 0.8 and c.recall > 0.8, (c.precision, c.recall)


def test_training_can_start_from_a_trained_manifold(fixture_dataset, tmp_path):
    ds = fixture_dataset
    cfg = PRESETS["tiny"]
    J = len(ds.skeleton.names)
    params = manifold.model.init_params(cfg.model, J, jax.random.PRNGKey(123))  # not the loop's own seed
    start = manifold.ManifoldModel(cfg.model, params, ds.stats.feature_mean, ds.stats.feature_std, ds.stats.hip_std,
                                   ds.skeleton, ds.profile, {"path": "start.msgpack", "step": 7}, cfg.data.window)
    # a loss-only field may differ (here the prior rows); the network may not
    run = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, prior_fraction=0.25))
    got = train_manifold(ds, tmp_path / "a", run, init_from=start, stop_after=0)
    tree_allclose(got.params, params, atol=0)
    own = manifold.model.init_params(cfg.model, J, jax.random.fold_in(jax.random.PRNGKey(cfg.train.seed), 10**6))
    assert max(float(np.abs(np.asarray(a) - np.asarray(b)).max())
               for a, b in zip(jax.tree_util.tree_leaves(own), jax.tree_util.tree_leaves(params))) > 1e-2
    import json
    saved = json.loads((tmp_path / "a" / "config.json").read_text())
    assert saved["init_from"]["path"] == "start.msgpack" and saved["init_from"]["step"] == 7
    assert saved["model_config"]["prior_fraction"] == 0.25 and saved["init_from"]["model_config"]["prior_fraction"] == 0.0
    wider = dataclasses.replace(start, config=dataclasses.replace(cfg.model, width=64))
    with pytest.raises(ValueError, match=r"another network than this run's.*'width': \(64, 32\)"):
        train_manifold(ds, tmp_path / "b", cfg, init_from=wider)
    other = dataclasses.replace(start, feature_std=np.asarray(ds.stats.feature_std) * 1.1)
    with pytest.raises(ValueError, match="another feature std"):
        train_manifold(ds, tmp_path / "c", cfg, init_from=other)
