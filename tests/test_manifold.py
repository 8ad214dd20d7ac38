"""The CVAE manifold: shapes, variants, KL, training smoke run, round trip, storage."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from conftest import CLIPS
from jaxcontact import datasets as D
from jaxcontact.manifold_model import PRESETS, load_manifold, train_manifold
from jaxcontact.models.manifold import CONFIGS, Manifold, kl_divergence


def tiny(variant="sequence"):
    return dataclasses.replace(CONFIGS["tiny"], variant=variant)


@pytest.mark.parametrize("variant", ["sequence", "frame", "nohip"])
def test_shapes_and_jit(variant):
    net = Manifold(tiny(variant), 24)
    x, h = jnp.ones((3, 20, 24)), jnp.ones((3, 20, 3))
    params = net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]
    mu, logvar = jax.jit(lambda p, x, h: net.apply({"params": p}, x, h, method=Manifold.encode))(params, x, h)
    expect = (3, 20, 4) if variant == "frame" else (3, 2, 32)
    assert mu.shape == logvar.shape == expect == (3,) + net.latent_shape(20)
    y = jax.jit(lambda p, z, h: net.apply({"params": p}, z, h, method=Manifold.decode))(params, mu, h)
    assert y.shape == (3, 20, 24)
    # the hip conditions the decoder, except in the no-hip (MLD) variant
    y2 = net.apply({"params": params}, mu, h * 2.0, method=Manifold.decode)
    if variant == "nohip":
        np.testing.assert_allclose(y2, y, atol=1e-6)
        assert "query" not in params
    else:
        assert float(jnp.abs(y2 - y).max()) > 1e-4
    if variant == "frame":
        assert params["phases"].shape == (4, 32)  # learned key/value "motion phases"


def test_paper_config_matches_the_spec():
    c = CONFIGS["paper"]
    assert (c.width, c.encoder_layers, c.decoder_layers, c.latent_tokens, c.heads, c.ffn) == (256, 9, 9, 8, 4, 1024)
    assert PRESETS["paper"].train.learning_rate == 1e-4 and PRESETS["paper"].train.weight_decay == 1e-2
    net = Manifold(c, 12 * 21)
    p = jax.eval_shape(lambda: net.init({"params": jax.random.PRNGKey(0)}, jnp.zeros((1, 64, 252)), jnp.zeros((1, 64, 3))))
    names = set(p["params"]["encoder"])
    assert {"in_0", "in_3", "middle", "out_3", "skip_3"} <= names  # MLD's U-Net: 4 in, 1 middle, 4 out


def test_kl_by_hand():
    mu = jnp.array([1.0, 0.0, -2.0])
    logvar = jnp.array([0.0, np.log(4.0), np.log(0.25)])
    expect = [0.5, 0.5 * (4 - 1 - np.log(4.0)), 0.5 * (4 + 0.25 - 1 - np.log(0.25))]
    np.testing.assert_allclose(kl_divergence(mu, logvar), expect, rtol=1e-6)
    assert float(kl_divergence(jnp.zeros(2), jnp.zeros(2)).sum()) == 0.0


@pytest.mark.parametrize("reduction", ["mean", "sum"])
def test_loss_reduces_the_kl_as_configured(reduction):
    from jaxcontact.manifold_model import manifold_loss

    cfg = dataclasses.replace(CONFIGS["tiny"], beta=0.5, kl_reduction=reduction)
    net = Manifold(cfg, 24)
    x, h = jax.random.normal(jax.random.PRNGKey(1), (3, 10, 24)), jnp.ones((3, 10, 3))
    params = net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]
    loss, aux = manifold_loss(net, cfg)(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    mu, logvar = (np.asarray(a, np.float64) for a in net.apply({"params": params}, x, h, method=Manifold.encode))
    kl = 0.5 * (mu**2 + np.exp(logvar) - 1.0 - logvar)  # (3, 2, 32) by hand
    np.testing.assert_allclose(aux["kl"], kl.mean(), rtol=1e-5)
    penalty = kl.mean() if reduction == "mean" else kl.sum(axis=(1, 2)).mean()
    np.testing.assert_allclose(loss, aux["reconstruction"] + 0.5 * penalty, rtol=1e-5)


def test_integrated_velocity_error_against_a_float64_loop():
    """The drift of velocity-based reconstruction, placed frame by frame with scipy rotations in float64:
    joint j at frame t sits at R(0) p_j(0) + Σ_{s<t} R(s) v_j(s), R the heading integrated from the hip."""
    from scipy.spatial.transform import Rotation

    from jaxcontact.manifold_model import integrated_velocity_error

    rng = np.random.default_rng(3)
    B, T, J = 2, 7, 3
    mean = rng.normal(size=(J, 12))
    std = np.repeat(rng.uniform(0.5, 3.0, size=(J, 4)), 3, axis=1)  # pooled per 3-vector, as the stats are
    hip_std = np.array([2.0, 2.0, 0.1])
    x, y = rng.normal(size=(2, B, T, 12 * J))
    h = rng.normal(size=(B, T, 3))
    got = np.asarray(integrated_velocity_error(*(jnp.asarray(a, jnp.float32) for a in (y, x, h)), mean, std, hip_std))

    def place(feat, hip):
        f = feat.reshape(T, J, 12) * std + mean
        yaw = np.concatenate([[0.0], np.cumsum(hip[:-1, 2] * hip_std[2])])
        R = [Rotation.from_rotvec([0.0, a, 0.0]) for a in yaw]
        out = [R[0].apply(f[0, :, 0:3])]
        for t in range(1, T):
            out.append(out[-1] + R[t - 1].apply(f[t - 1, :, 3:6]))
        return np.stack(out)

    for b in range(B):
        expect = (place(y[b], h[b]) - place(x[b], h[b])) / std[:, 0:3]
        np.testing.assert_allclose(got[b], expect, atol=2e-4)
    # exact features give no drift; a bias of 0.3 cm/frame on one vertical velocity grows as 0.3·t
    np.testing.assert_allclose(integrated_velocity_error(jnp.asarray(x, jnp.float32), jnp.asarray(x, jnp.float32),
                                                         jnp.asarray(h, jnp.float32), mean, std, hip_std), 0.0, atol=1e-6)
    bias = np.zeros((J, 12))
    bias[1, 4] = 0.3 / std[1, 4]
    d = np.asarray(integrated_velocity_error(jnp.asarray(x + bias.reshape(-1), jnp.float32), jnp.asarray(x, jnp.float32),
                                             jnp.asarray(h, jnp.float32), mean, std, hip_std))
    np.testing.assert_allclose(d[0, :, 1, 1] * std[1, 1], 0.3 * np.arange(T), atol=1e-5)
    assert np.abs(np.delete(d[0].reshape(T, -1), 4, axis=1)).max() < 1e-5


def test_foot_contact_error_by_hand():
    """Two joints, one of them a foot; the data's foot is still (|v|² < ε_v = 1) at frames 0 and 2 only."""
    from jaxcontact.manifold_model import foot_contact_error

    J, T = 2, 3
    mean, std = np.zeros((J, 12)), np.full((J, 12), 2.0)
    data = np.zeros((1, T, J, 12))
    data[0, :, 1, 3:6] = [[0.5, 0.0, 0.5], [1.0, 0.5, 0.0], [0.0, 0.0, 0.9]]  # |v|² 0.5, 1.25, 0.81 cm²
    data[0, :, 0, 3:6] = 0.1  # not a foot: ignored
    pred = np.zeros((1, T, J, 12))
    pred[0, :, 1, 3:6] = [[2.0, 0.0, 0.0], [4.0, 4.0, 4.0], [0.0, 2.0, 2.0]]  # cm per frame
    pred[0, :, 0, 3:6] = 9.0
    norm = lambda a: jnp.asarray((a - mean) / std, jnp.float32).reshape(1, T, 12 * J)
    got = float(foot_contact_error(norm(pred), norm(data), mean, std, (1,), 1.0))
    # frames 0 and 2 count: Σ (v/σ)² / 3 = (1 + 0 + 0) / 3 and (0 + 1 + 1) / 3; mean over 3 frames × 1 foot
    np.testing.assert_allclose(got, (1 / 3 + 2 / 3) / 3, rtol=1e-6)


def test_loss_adds_the_weighted_integrated_velocity_term():
    from jaxcontact.manifold_model import integrated_velocity_error, manifold_loss

    cfg = dataclasses.replace(CONFIGS["tiny"], velocity_integral_weight=0.7, foot_contact_weight=0.3)
    J = 2
    net = Manifold(cfg, 12 * J)
    x, h = jax.random.normal(jax.random.PRNGKey(1), (3, 10, 12 * J)), 0.1 * jnp.ones((3, 10, 3))
    params = net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]
    stats = (np.zeros((J, 12)), np.full((J, 12), 2.0), np.ones(3))
    with pytest.raises(ValueError, match="normalisation stats"):
        manifold_loss(net, cfg)
    with pytest.raises(ValueError, match="the foot joints and eps_v"):
        manifold_loss(net, cfg, stats)
    loss, aux = manifold_loss(net, cfg, stats, (1,), 4.0)(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    plain = dataclasses.replace(cfg, velocity_integral_weight=0.0, foot_contact_weight=0.0)
    base, _ = manifold_loss(net, plain)(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    np.testing.assert_allclose(loss, base + 0.7 * aux["velocity_drift"] + 0.3 * aux["foot_contact"], rtol=1e-5)
    assert float(aux["velocity_drift"]) > 0 and float(aux["foot_contact"]) > 0


@pytest.fixture(scope="module")
def fixture_dataset(tmp_path_factory):
    src = D.discover([CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"])
    return D.build_dataset(sources=src, config=PRESETS["tiny"].data, cache=tmp_path_factory.mktemp("cache"))


def rec_error(model, ds):
    b = ds.batch(ds.window_ids("all"))
    return float(np.mean(np.abs(np.asarray(model.project(b["features"], b["hip"])) - b["features"])
                         / ds.stats.feature_std))


def test_training_improves_round_trip_and_storage(fixture_dataset, tmp_path):
    ds = fixture_dataset
    cfg = PRESETS["tiny"]
    before = train_manifold(ds, tmp_path / "a", dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, steps=2)))
    assert before.info["last_metrics"]["compiled_step_variants"] == 1
    after = train_manifold(ds, tmp_path / "b", dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, steps=60)))
    e0, e1 = rec_error(before, ds), rec_error(after, ds)
    assert e1 < 0.8 * e0, (e0, e1)
    # the workdir and a bundled file (float32 and bfloat16) load back to the same model
    from_dir = load_manifold(tmp_path / "b")
    b = ds.batch([0, 1])
    ref = np.asarray(after.project(b["features"], b["hip"]))
    np.testing.assert_allclose(np.asarray(from_dir.project(b["features"], b["hip"])), ref, atol=1e-5)
    after.save(tmp_path / "m.msgpack")
    np.testing.assert_allclose(np.asarray(load_manifold(tmp_path / "m.msgpack").project(b["features"], b["hip"])), ref, atol=1e-5)
    after.save(tmp_path / "h.msgpack", dtype="bfloat16")
    half = np.asarray(load_manifold(tmp_path / "h.msgpack").project(b["features"], b["hip"]))
    assert np.abs(half - ref).max() < 0.05 * np.abs(ref).max()
    # clips of any length go through overlapping training-length windows
    sl = ds.clip_slice(0)
    feats, hip = np.asarray(ds.features[sl]), np.asarray(ds.hip[sl])
    proj = after.project_clip(feats, hip)
    assert proj.shape == feats.shape and np.all(np.isfinite(proj))
    smp = after.sample_clip(hip[:50], 3, jax.random.PRNGKey(0))
    assert smp.shape == (3, 50) + feats.shape[1:]
    gp = after.animate(jnp.asarray(smp), jnp.broadcast_to(hip[:50], (3, 50, 3)))
    assert gp.shape == (3, 50, 21, 3) and np.all(np.isfinite(np.asarray(gp)))
    # a model's own drift gain is stored with it and is what animate uses unless told otherwise
    tuned = dataclasses.replace(after, drift_gain=0.2)
    tuned.save(tmp_path / "k.msgpack")
    back = load_manifold(tmp_path / "k.msgpack")
    assert back.drift_gain == 0.2 and after.drift_gain == 0.0
    hb = jnp.broadcast_to(hip[:50], (3, 50, 3))
    np.testing.assert_allclose(np.asarray(back.animate(smp, hb)), np.asarray(after.animate(smp, hb, drift_gain=0.2)), atol=1e-4)
    assert np.abs(np.asarray(back.animate(smp, hb)) - np.asarray(gp)).max() > 1e-3
    with pytest.raises(ValueError, match="drift_gain must be in"):
        dataclasses.replace(after, drift_gain=1.5)
    with pytest.raises(ValueError, match="step applies to training workdirs"):
        load_manifold(tmp_path / "k.msgpack", step=25)
    with pytest.raises(FileNotFoundError, match="no checkpoint of step 7"):
        load_manifold(tmp_path / "b", step=7)


def test_cli_train_eval_sample_project(tmp_path, monkeypatch, capsys):
    import json

    from jaxcontact import load_bvh
    from jaxcontact.cli import main

    monkeypatch.setenv("JAXCONTACT_CACHE", str(tmp_path / "cache"))
    clips = [str(CLIPS / "dataset-1_walk_normal_001.bvh.gz"), str(CLIPS / "dataset-2_walk_normal_001.bvh.gz")]
    w = str(tmp_path / "w")
    assert main(["train-manifold", "--data", *clips, "--config", "tiny", "--workdir", w, "--steps", "2",
                 "--lr-schedule", "cosine", "--final-lr-fraction", "0.1"]) == 0
    saved = json.loads((tmp_path / "w" / "config.json").read_text())["train"]
    assert (saved["lr_schedule"], saved["final_lr_fraction"], saved["steps"]) == ("cosine", 0.1, 2)
    capsys.readouterr()
    # a decayed run cannot silently change its schedule's end on resume
    assert main(["train-manifold", "--data", *clips, "--config", "tiny", "--workdir", w, "--steps", "3",
                 "--lr-schedule", "cosine", "--final-lr-fraction", "0.1", "--resume"]) == 2
    assert "decays its learning rate until step 2" in capsys.readouterr().err
    assert main(["eval-manifold", "--checkpoint", w, "--data", *clips, "--samples", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert {"contact_precision", "contact_recall", "fmd_vel", "foot_skating", "foot_skating_data",
            "reconstruction_cm"} <= set(r)
    assert main(["eval-manifold", "--checkpoint", w, "--data", *clips, "--drift-gain", "1.5"]) == 2
    assert "--drift-gain must be in [0, 1]" in capsys.readouterr().err
    assert main(["sample", "--hip-from", clips[0], "-n", "2", "--out", str(tmp_path / "s"), "--checkpoint", w]) == 0
    files = sorted((tmp_path / "s").iterdir())
    assert len(files) == 2 and load_bvh(files[0]).num_frames == 195
    assert main(["project", clips[0], "-o", str(tmp_path / "p.bvh"), "--checkpoint", w]) == 0
    assert load_bvh(tmp_path / "p.bvh").num_frames == 195
    assert main(["project", clips[0], "-o", str(tmp_path / "p2.bvh"), "--checkpoint", w, "--drift-gain", "0.2"]) == 0
    a, b = load_bvh(tmp_path / "p.bvh"), load_bvh(tmp_path / "p2.bvh")
    assert np.abs(np.asarray(a.rotations) - np.asarray(b.rotations)).max() > 1e-6  # the gain reaches the file
    # a skeleton the manifold was not trained on is refused with a clear message
    capsys.readouterr()
    assert main(["project", str(CLIPS / "neutral_01_000.bvh.gz"), "-o", str(tmp_path / "x.bvh"), "--checkpoint", w]) == 2
    assert "skeleton" in capsys.readouterr().err


def test_velocity_self_drift_against_a_float64_loop_and_a_real_clip():
    """Decoded at x_t + R(t) p_j(t), reconstructed at x_0 + R(0) p_j(0) + Σ_{s<t} R(s) v_j(s): the root path
    x_t and heading R(t) integrated from the hip frame by frame with scipy rotations in float64."""
    from scipy.spatial.transform import Rotation

    from jaxcontact import load_bvh
    from jaxcontact.clip import encode_motion
    from jaxcontact.manifold_model import velocity_self_drift

    rng = np.random.default_rng(5)
    B, T, J = 2, 6, 3
    mean = rng.normal(size=(J, 12))
    std = np.repeat(rng.uniform(0.5, 3.0, size=(J, 4)), 3, axis=1)
    hip_std = np.array([2.0, 2.0, 0.1])
    y = rng.normal(size=(B, T, 12 * J))
    h = rng.normal(size=(B, T, 3))
    got = np.asarray(velocity_self_drift(jnp.asarray(y, jnp.float32), jnp.asarray(h, jnp.float32), mean, std, hip_std))
    for b in range(B):
        f = y[b].reshape(T, J, 12) * std + mean
        hb = h[b] * hip_std
        yaw, root = [0.0], [np.zeros(3)]
        for t in range(1, T):
            root.append(root[-1] + Rotation.from_rotvec([0.0, yaw[-1], 0.0]).apply([hb[t - 1, 0], 0.0, hb[t - 1, 1]]))
            yaw.append(yaw[-1] + hb[t - 1, 2])
        R = [Rotation.from_rotvec([0.0, a, 0.0]) for a in yaw]
        decoded = np.stack([root[t] + R[t].apply(f[t, :, 0:3]) for t in range(T)])
        placed = [decoded[0]]
        for t in range(1, T):
            placed.append(placed[-1] + R[t - 1].apply(f[t - 1, :, 3:6]))
        np.testing.assert_allclose(got[b], (np.stack(placed) - decoded) / std[:, 0:3], atol=2e-4)
    # the features of real motion (a bundled BVH walk) are consistent: no drift over 64 frames
    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    feats, hip = np.asarray(clip.encoded.features)[:64], np.asarray(clip.encoded.hip)[:64]
    J = feats.shape[1]
    mean, std, hip_std = np.zeros((J, 12)), np.full((J, 12), 10.0), np.ones(3)
    d = np.asarray(velocity_self_drift(jnp.asarray(feats.reshape(1, 64, -1) / 10.0, jnp.float32),
                                       jnp.asarray(hip[None], jnp.float32), mean, std, hip_std))
    assert np.abs(d * 10.0).max() < 1e-2  # cm


def test_prior_rows_get_only_the_self_drift_and_foot_terms():
    from jaxcontact.manifold_model import manifold_loss

    with pytest.raises(ValueError, match="prior_fraction"):
        dataclasses.replace(CONFIGS["tiny"], prior_fraction=1.0)
    cfg = dataclasses.replace(CONFIGS["tiny"], velocity_integral_weight=0.7, foot_contact_weight=0.3, prior_fraction=0.25)
    J = 2
    net = Manifold(cfg, 12 * J)
    x, h = jax.random.normal(jax.random.PRNGKey(1), (4, 10, 12 * J)), 0.1 * jnp.ones((4, 10, 3))
    params = net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]
    stats = (np.zeros((J, 12)), np.full((J, 12), 2.0), np.ones(3))
    fn = manifold_loss(net, cfg, stats, (1,), 4.0)
    loss, aux = fn(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    # one row of four is decoded from the prior: the reconstruction and KL see the other three only
    x2 = x.at[3].set(0.0)  # row 3's data: still everywhere
    _, aux2 = fn(params, {"x": x2, "h": h}, jax.random.PRNGKey(2))
    for k in ("reconstruction", "kl", "velocity_drift", "prior_self_drift"):
        np.testing.assert_allclose(aux2[k], aux[k], rtol=1e-6)
    assert float(aux2["foot_contact"]) != float(aux["foot_contact"])  # the data's still frames of row 3 count
    x3 = x.at[0].set(-x[0])
    _, aux3 = fn(params, {"x": x3, "h": h}, jax.random.PRNGKey(2))
    assert float(aux3["reconstruction"]) != float(aux["reconstruction"])
    np.testing.assert_allclose(loss, aux["reconstruction"] + cfg.beta * aux["kl"] + 0.7 * aux["velocity_drift"]
                               + 0.3 * aux["foot_contact"], rtol=1e-5)
    most = manifold_loss(net, dataclasses.replace(cfg, prior_fraction=0.75), stats, (1,), 4.0)
    with pytest.raises(ValueError, match="no posterior rows"):  # round(0.75 · 2) = 2 of 2 rows
        most(params, {"x": x[:2], "h": h[:2]}, jax.random.PRNGKey(2))
    g = jax.grad(lambda p: fn(p, {"x": x, "h": h}, jax.random.PRNGKey(2))[0])(params)
    assert all(bool(jnp.all(jnp.isfinite(a))) for a in jax.tree_util.tree_leaves(g))


def test_bundled_manifold_follows_the_hip_of_a_walk():
    """The default manifold: motions sampled for a bundled walk's hip step when the walk steps."""
    from jaxcontact import load_bvh
    from jaxcontact.clip import encode_motion
    from jaxcontact.contacts import feature_contacts, foot_contacts
    from jaxcontact.metrics import contact_precision_recall

    model = load_manifold()  # the bundled default
    assert model.info["licence"].startswith("CC BY-NC 4.0")
    clip = encode_motion(load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"))
    hip, ref = clip.encoded.hip, clip.contacts.astype(bool)
    feet = tuple(model.skeleton.index(j) for j in clip.profile.foot_joints)
    n = 4
    # training-length windows, velocity-based reconstruction (as the held-out evaluation)
    pred, refs = [], []
    for s in (0, 64, 128):
        smp = model.sample(hip[s : s + 64], n, jax.random.PRNGKey(s))
        gp = np.asarray(model.animate(smp, jnp.broadcast_to(hip[s : s + 64], (n, 64, 3))))
        pred += list(np.asarray(foot_contacts(gp, feet)))
        refs += [ref[s : s + 64]] * n
        # different z, different motions (not a collapsed decoder)
        assert np.linalg.norm(gp[0] - gp[1], axis=-1).mean() > 1.0
    c = contact_precision_recall(pred, refs)
    assert c.precision > 0.6 and c.recall > 0.6, (c.precision, c.recall)
    # the whole clip through cross-faded windows, judged on the decoded features
    feats = model.sample_clip(hip, n, jax.random.PRNGKey(0))
    c = contact_precision_recall(list(np.asarray(feature_contacts(feats, feet))), [ref] * n)
    assert c.precision > 0.8 and c.recall > 0.8, (c.precision, c.recall)
