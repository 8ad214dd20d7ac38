"""f_δ as a pytree: the bundled model's states, its smooth probability and gradients, storage, and its
logits against an independent numpy convolution stack in float64."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS, count_compiles, tree_allclose

import jaxcontact as jc
from jaxcontact import fdelta
from jaxcontact.nn.contact_net import ContactNetConfig


@pytest.fixture(scope="module")
def walk():
    return jc.encode_motion(jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"))


@pytest.fixture(scope="module")
def model():
    return jc.load_fdelta()


def test_bundled_fdelta_predicts_walk_contacts(model, walk):
    assert model.info["profile"] == "bandai" and "CC BY-NC" in model.info["licence"]
    res = fdelta.evaluate_contact(model, [(walk.hip, walk.contacts)])
    assert res["events"] > 20 and res["precision"] > 0.9 and res["recall"] > 0.9
    assert res["mode"] is None and res["drift_gain"] is None  # judged on the data's own hip, no reconstruction


def test_states_are_the_hard_sigmoid_at_one_half(model, walk):
    h = jnp.asarray(walk.hip)
    states = np.asarray(fdelta.predict(model, h))
    hard = np.asarray(fdelta.hard_probability(model, h))
    smooth = np.asarray(fdelta.probability(model, h))
    assert states.dtype == bool and states.shape == (walk.num_frames, 2)
    np.testing.assert_array_equal(states, hard > 0.5)
    np.testing.assert_array_equal(states, smooth > 0.5)  # the smooth output crosses 1/2 where the paper's does
    assert 0.3 < states.mean() < 0.7
    # the smooth probability is σ(2x/3) of the logits
    x = np.asarray(fdelta.logits(model, h), np.float64)
    np.testing.assert_allclose(smooth, 1 / (1 + np.exp(-2 * x / 3)), atol=2e-7)
    np.testing.assert_allclose(hard, np.clip(x / 6 + 0.5, 0, 1), atol=2e-7)


def test_smooth_probability_has_a_gradient_on_every_stance_frame(model, walk):
    """The HardSigmoid saturates (zero gradient) on most frames of the trained model; the smooth
    probability of each stance frame responds to the hip."""
    h = jnp.asarray(walk.hip)
    stance = walk.contacts.astype(bool)

    def jac(fn):
        j = jax.jacrev(lambda hh: fn(model, hh))(h)  # (F, 2, F, 3)
        return np.abs(np.asarray(j)).sum(axis=(2, 3))  # (F, 2)

    smooth, hard = jac(fdelta.probability), jac(fdelta.hard_probability)
    assert np.all(np.isfinite(smooth))
    assert np.all(smooth[stance] > 1e-6), smooth[stance].min()
    assert np.mean(hard[stance] == 0) > 0.5  # why the smooth output exists


def test_model_is_a_pytree_argument_of_jit_vmap_and_grad(model, walk):
    leaves = jax.tree_util.tree_leaves(model)
    n_params = len(jax.tree_util.tree_leaves(model.params))
    assert len(leaves) == n_params + 1  # the parameters and the hip std; config and info are static
    h = jnp.asarray(walk.hip[:64])
    h2 = h + 0.0  # another array of the same shape
    f = jax.jit(fdelta.probability)
    with count_compiles() as n:
        a = f(model, h)
        b = f(model, h2)
    assert n[0] == 1
    with count_compiles() as n:  # called eagerly, one program per shape (not op by op), whatever the values
        fdelta.predict(model, walk.hip[:41])
        fdelta.predict(model, walk.hip[41:82])
    assert n[0] <= 1, f"{n[0]} compilations"
    np.testing.assert_allclose(a, fdelta.probability(model, h), atol=1e-6)
    np.testing.assert_array_equal(a, b)
    hb = jnp.stack([h, h * 0.8, h * 1.2])
    tree_allclose(jax.vmap(fdelta.probability, in_axes=(None, 0))(model, hb),
                  jnp.stack([fdelta.probability(model, x) for x in hb]), atol=1e-6)
    g = jax.grad(lambda m: jnp.sum(fdelta.probability(m, h)))(model)
    gl = jax.tree_util.tree_leaves(g.params)
    assert all(np.all(np.isfinite(x)) for x in gl) and max(float(jnp.abs(x).max()) for x in gl) > 0
    with pytest.raises(ValueError, match=r"\(\.\.\., T, 3\)"):
        fdelta.logits(model, h[:, :2])


def test_save_load_round_trip(model, tmp_path):
    path = tmp_path / "f.msgpack"
    model.save(path)
    back = fdelta.load(path)
    assert back.config == model.config and back.info == model.info
    tree_allclose(back.params, model.params)
    tree_allclose(back.hip_std, model.hip_std)
    (tmp_path / "g.msgpack").write_bytes(path.read_bytes())  # parameters without their .json
    with pytest.raises(FileNotFoundError, match="g.json"):
        fdelta.load(tmp_path / "g.msgpack")
    with pytest.raises(FileNotFoundError, match="no config.json"):
        fdelta.load(tmp_path)


def _numpy_logits(params, cfg: ContactNetConfig, hip, hip_std):
    """The supplement's stack written out in numpy float64: reflect padding, 1-D convolutions, ReLU,
    residual middle layers."""

    def conv(x, p, k):
        pad = (k - 1) // 2
        x = np.pad(x, [(pad, k - 1 - pad), (0, 0)], mode="reflect") if pad else x
        w, b = np.asarray(p["kernel"], np.float64), np.asarray(p["bias"], np.float64)  # (k, Cin, Cout)
        T = x.shape[0] - k + 1
        return sum(x[i : i + T] @ w[i] for i in range(k)) + b

    k = cfg.kernels
    x = np.asarray(hip, np.float64) / np.asarray(hip_std, np.float64)
    x = np.maximum(conv(x, params["conv_in"], k[0]), 0)
    for i, ki in enumerate(k[1:-1]):
        x = x + np.maximum(conv(x, params[f"res_{i}"], ki), 0)
    return conv(x, params["conv_out"], k[-1])


def test_logits_against_numpy_float64(model, walk, x64):
    params = jax.tree_util.tree_map(lambda a: np.asarray(a, np.float64), model.params)
    m64 = fdelta.ContactModel(model.config, params, np.asarray(model.hip_std, np.float64))
    h = np.asarray(walk.hip[:100], np.float64)
    got = np.asarray(fdelta.logits(m64, h))
    assert got.dtype == np.float64
    np.testing.assert_allclose(got, _numpy_logits(params, model.config, h, model.hip_std), atol=1e-10)


def test_evaluation_of_a_constant_model_has_known_values(model, walk):
    """Weights 0 and an output bias of +1 on the left leg, −1 on the right: always left contact, never right.
    No contact changes are predicted, so precision 0 and recall 0; frame accuracy is the labels' share of
    left stance and right swing; scaling the hip changes nothing."""
    params = jax.tree_util.tree_map(jnp.zeros_like, model.params)
    params["conv_out"]["bias"] = jnp.array([1.0, -1.0])
    const = fdelta.ContactModel(model.config, params, model.hip_std)
    clips = [(walk.hip, walk.contacts), (walk.hip[:100], walk.contacts[:100])]
    r = fdelta.evaluate_contact(const, clips)
    labels = np.concatenate([c for _, c in clips]).astype(bool)
    assert r["predicted_events"] == 0 and r["precision"] == 0.0 and r["recall"] == 0.0
    assert r["events"] == sum(len(jc.metrics.contact_events(c)) for _, c in clips) > 20
    assert r["frame_accuracy"] == pytest.approx((labels[:, 0].sum() + (~labels[:, 1]).sum()) / labels.size)
    assert (r["scaled_precision"], r["scaled_recall"]) == (0.0, 0.0) and r["frames"] == len(labels) // 1
    # the bundled model on the same clips: its frame accuracy is the share of frames its states get right
    b = fdelta.evaluate_contact(model, clips)
    states = np.concatenate([np.asarray(fdelta.predict(model, h)) for h, _ in clips])
    assert b["frame_accuracy"] == pytest.approx(float(np.mean(states == labels)))
