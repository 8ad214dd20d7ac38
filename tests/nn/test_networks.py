"""The CVAE manifold: shapes, variants, KL, training smoke run, round trip, storage. / Training machinery: compile once, data-parallel equality, kill-and-resume, non-finite guard."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import fresh_params

from jaxcontact.manifold import CONFIGS as PRESETS
from jaxcontact.manifold.configs import CONFIGS
from jaxcontact.nn.contact_net import (
    ContactNet,
    ContactNetConfig,
    hard_sigmoid,
    surrogate_bce,
)
from jaxcontact.nn.manifold import Manifold


def tiny(variant="sequence"):
    return dataclasses.replace(CONFIGS["tiny"].model, variant=variant)


@pytest.mark.parametrize("variant", ["sequence", "frame", "nohip"])
def test_shapes_and_jit(variant):
    net = Manifold(tiny(variant), 24)
    x, h = jnp.ones((3, 20, 24)), jnp.ones((3, 20, 3))
    # random parameters of the init's shapes (Flax's init, run op by op, takes seconds; it is not under test)
    params = fresh_params(jax.eval_shape(lambda: net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]), 0, spread=0.1)
    mu, logvar = jax.jit(lambda p, x, h: net.apply({"params": p}, x, h, method=Manifold.encode))(params, x, h)
    expect = (3, 20, 4) if variant == "frame" else (3, 2, 32)
    assert mu.shape == logvar.shape == expect == (3,) + net.latent_shape(20)
    decode = jax.jit(lambda p, z, h: net.apply({"params": p}, z, h, method=Manifold.decode))
    y = decode(params, mu, h)
    assert y.shape == (3, 20, 24)
    # the hip conditions the decoder, except in the no-hip (MLD) variant
    y2 = decode(params, mu, h * 2.0)
    if variant == "nohip":
        np.testing.assert_allclose(y2, y, atol=1e-6)
        assert "query" not in params
    else:
        assert float(jnp.abs(y2 - y).max()) > 1e-4
    if variant == "frame":
        assert params["phases"].shape == (4, 32)  # learned key/value "motion phases"


def test_paper_config_matches_the_spec():
    c = CONFIGS["paper"].model
    assert (c.width, c.encoder_layers, c.decoder_layers, c.latent_tokens, c.heads, c.ffn) == (256, 9, 9, 8, 4, 1024)
    assert PRESETS["paper"].train.learning_rate == 1e-4 and PRESETS["paper"].train.weight_decay == 1e-2
    net = Manifold(c, 12 * 21)
    p = jax.eval_shape(lambda: net.init({"params": jax.random.PRNGKey(0)}, jnp.zeros((1, 64, 252)), jnp.zeros((1, 64, 3))))
    names = set(p["params"]["encoder"])
    assert {"in_0", "in_3", "middle", "out_3", "skip_3"} <= names  # MLD's U-Net: 4 in, 1 middle, 4 out


def test_contact_net_shapes_padding_and_losses():
    net = ContactNet(ContactNetConfig())
    h = jnp.ones((2, 40, 3))
    params = net.init(jax.random.PRNGKey(0), h)["params"]
    assert set(params) == {"conv_in", "res_0", "res_1", "res_2", "conv_out"}
    assert params["conv_in"]["kernel"].shape == (11, 3, 32) and params["conv_out"]["kernel"].shape == (1, 32, 2)
    out = net.apply({"params": params}, h)
    assert out.shape == (2, 40, 2)
    assert net.apply({"params": params}, jnp.ones((40, 3))).shape == (40, 2)
    # hard sigmoid is PyTorch's clamp(x/6 + 1/2, 0, 1)
    np.testing.assert_allclose(hard_sigmoid(jnp.array([-4.0, -3.0, 0.0, 1.5, 3.0, 9.0])), [0, 0, 0.5, 0.75, 1, 1])
    # the surrogate loss equals the logistic cross-entropy of 2x/3, finite with a gradient everywhere
    x = jnp.array([-30.0, -1.0, 0.0, 2.0, 30.0])
    y = jnp.array([1.0, 0.0, 1.0, 1.0, 0.0])
    z = np.asarray(x, np.float64) * 2 / 3
    ref = np.logaddexp(0, -z) + (1 - np.asarray(y, np.float64)) * z  # −[y log σ(z) + (1 − y) log(1 − σ(z))]
    np.testing.assert_allclose(surrogate_bce(x, y), ref, rtol=1e-5)
    g = jax.grad(lambda x: jnp.sum(surrogate_bce(x, y)))(x)
    assert np.all(np.isfinite(g)) and abs(float(g[0])) > 0.5
