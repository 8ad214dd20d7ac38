"""The torch twins of the style-transfer stage against the Flax networks. The generator: every code (the
four style levels, z_ct, z_tj) and the outputs (H, z) in float32 and float64 on a small generator of the
paper's head with random values in every parameter; weights both ways; the gradient of a scalar of the
outputs with respect to every parameter and to the inputs. The whole window-level transfer on the bundled
generator, with the paper's dials and with the file's own. The style classifier: logits and embedding, weights both ways. Skipped, with a
message, only where PyTorch is not installed."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="PyTorch is not installed (pip install -e '.[torch]')")

from helpers import fresh_params  # noqa: E402

from jaxcontact.nn.generator import Generator as JGenerator  # noqa: E402
from jaxcontact.torch import flax_to_state_dict, from_torch, to_torch  # noqa: E402
from jaxcontact.torch.generator import Generator  # noqa: E402
from jaxcontact.transfer import CONFIGS  # noqa: E402
from jaxcontact.transfer import model as tm  # noqa: E402

# the paper's head (no hip residual), odd sizes: a transformer width of 18 (9 sine and 9 cosine columns), 3 latent
# tokens of 10, a graph embedding narrower than the joint level (the Flax layer's sum-first path) and equal widths
SMALL = dataclasses.replace(CONFIGS["tiny"].model, width=18, latent_tokens=3, latent_width=10, hip_residual=False)


@pytest.fixture(scope="module")
def bundled():
    return tm.load()


def _models(bundled):
    small = dataclasses.replace(bundled, config=SMALL, params=fresh_params(
        tm.param_template(SMALL, bundled.graph, bundled.manifold.num_joints, bundled.window), 5, spread=0.1))
    return {"bundled": bundled, "small": small}


def _rel(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.abs(a - b).max() / max(1.0, np.abs(b).max())


def _jax_all(net, params, xs, xc, h):
    """Every code and the outputs, in one compiled program."""

    def f(p, a, b, c):
        v = {"params": p}
        z_s = net.apply(v, a, method=JGenerator.style)
        z_ct = net.apply(v, b, method=JGenerator.contact)
        z_tj = net.apply(v, c, method=JGenerator.trajectory)
        H, z = net.apply(v, z_s, z_ct, z_tj, hip_base=c, method=JGenerator.generate)
        return (*z_s, z_ct, z_tj, H, z)

    return jax.jit(f)(params, jnp.asarray(xs), jnp.asarray(xc), jnp.asarray(h))


def _torch_all(net, xs, xc, h):
    z_s = net.style(xs)
    z_ct, z_tj = net.contact(xc), net.trajectory(h)
    return (*z_s, z_ct, z_tj, *net.generate(z_s, z_ct, z_tj, hip_base=h))


NAMES = ("style 1", "style 2", "style 3", "style 4", "z_ct", "z_tj", "H", "z")


def test_generator_twin_matches_flax_code_by_code(bundled, x64):
    """The small generator (the bundled one's outputs are checked through the whole transfer, below)."""
    name = "small"
    model = _models(bundled)[name]
    J = model.manifold.num_joints
    rng = np.random.default_rng(0)
    T = 40  # a multiple of 8 that is not the training window
    for dtype, tol, tdt in ((np.float32, 1e-5, torch.float32), (np.float64, 1e-10, torch.float64)):
        params = jax.tree_util.tree_map(lambda a: np.asarray(a, dtype), model.params)
        net = Generator(model.config, model.graph).to(tdt).eval()
        net.load_state_dict(flax_to_state_dict(params))  # strict: every name and shape matches
        xs, xc = (rng.normal(size=(2, T, J, 12)).astype(dtype) for _ in range(2))
        h = rng.normal(size=(2, T, 3)).astype(dtype)
        want = _jax_all(model.net, params, xs, xc, h)
        with torch.no_grad():
            got = _torch_all(net, *(torch.from_numpy(a) for a in (xs, xc, h)))
        assert [tuple(g.shape) for g in got] == [tuple(w.shape) for w in want]
        for k, g, w in zip(NAMES, got, want):
            assert g.dtype == tdt and _rel(g.numpy(), w) < tol, (name, dtype.__name__, k, _rel(g.numpy(), w))
        # the forward call chains the same pieces
        with torch.no_grad():
            H, z = net(*(torch.from_numpy(a) for a in (xs, xc, h)))
        assert _rel(H.numpy(), want[6]) < tol and _rel(z.numpy(), want[7]) < tol


def test_generator_weights_both_ways_bit_identically(bundled):
    for model in _models(bundled).values():
        module, sd = to_torch(model)
        assert isinstance(module, Generator) and not module.training
        assert all(k in sd for k in ("latent_tokens", "blocks_0.self_attn.in_proj_weight",
                                     "style_encoder.joints.gcn.edge_importance", "trajectory_cnn.res_2_2.weight"))
        back = from_torch(sd, model.config, like=model)
        assert back.config == model.config and back.manifold is model.manifold and back.graph == model.graph
        a, b = jax.tree_util.tree_leaves_with_path(back.params), jax.tree_util.tree_leaves_with_path(model.params)
        assert [p for p, _ in a] == [p for p, _ in b]
        for (path, x), (_, y) in zip(a, b):
            assert np.asarray(x).dtype == np.float32 and np.array_equal(np.asarray(x), np.asarray(y)), path
    with pytest.raises(TypeError, match="needs like="):
        from_torch(sd, SMALL)
    from jaxcontact.torch import exported_program, torchscript

    for export in (exported_program, torchscript):  # the file exports are of f_δ and the manifold's decoder
        with pytest.raises(TypeError, match="the exports are of f_δ"):
            export(bundled)
    sd.pop("fuse.bias")
    with pytest.raises(KeyError, match="fuse.bias"):
        from_torch(sd, SMALL, like=_models(bundled)["small"])


def test_generator_twin_gradients_match_flax(bundled, x64):
    """d/dθ and d/dx of Σ H² + Σ z² (float64), every parameter and both motions and the hip, the small model
    (random values in every parameter; its graph and skeleton the bundled model's)."""
    model = _models(bundled)["small"]
    J = model.manifold.num_joints
    rng = np.random.default_rng(1)
    T = 32
    xs, xc = (rng.normal(size=(1, T, J, 12)) for _ in range(2))
    h = rng.normal(size=(1, T, 3))
    params = jax.tree_util.tree_map(lambda a: np.asarray(a, np.float64), model.params)

    def scalar(p, a, b, c):
        H, z = model.net.apply({"params": p}, a, b, c)
        return jnp.sum(H ** 2) + jnp.sum(z ** 2)

    g_params, g_xs, g_xc, g_h = jax.jit(jax.grad(scalar, argnums=(0, 1, 2, 3)))(params, xs, xc, h)
    net = Generator(model.config, model.graph).to(torch.float64).eval()
    net.load_state_dict(flax_to_state_dict(params))
    inputs = [torch.from_numpy(a).requires_grad_(True) for a in (xs, xc, h)]
    H, z = net(*inputs)
    (H.pow(2).sum() + z.pow(2).sum()).backward()
    want = flax_to_state_dict(jax.tree_util.tree_map(np.asarray, g_params))  # the gradients in the twin's layout
    grads = {k: p.grad for k, p in net.named_parameters()}
    assert sorted(grads) == sorted(want)
    top = max(float(np.abs(w.numpy()).max()) for w in want.values())
    for k, g in grads.items():  # against each parameter's largest gradient (the contact encoder's embedding bias,
        w = want[k].numpy()     # before an instance norm, has none: there against a millionth of the largest)
        assert np.abs(g.numpy() - w).max() / max(np.abs(w).max(), 1e-6 * top) < 1e-8, k
    for t, w in zip(inputs, (g_xs, g_xc, g_h)):
        w = np.asarray(w)
        assert np.abs(w).max() > 0 and np.abs(t.grad.numpy() - w).max() / np.abs(w).max() < 1e-8


def test_style_classifier_twin_matches_flax_and_weights_go_both_ways(x64):
    """The bundled style classifier's network: logits and the embedding style FMD compares, on windows of 64
    frames and of an odd 37, float32 to 1e-5 and float64 to 1e-10; its weights come back bit-identically."""
    from jaxcontact import load_style_classifier
    from jaxcontact.nn.classifier import StyleNet as JStyleNet
    from jaxcontact.torch import StyleNet

    clf = load_style_classifier()
    D = int(np.prod(np.shape(clf.feature_mean)))
    rng = np.random.default_rng(2)
    for dtype, tol, tdt in ((np.float32, 1e-5, torch.float32), (np.float64, 1e-10, torch.float64)):
        params = jax.tree_util.tree_map(lambda a: np.asarray(a, dtype), clf.params)
        net = StyleNet(clf.config, D).to(tdt).eval()
        net.load_state_dict(flax_to_state_dict(params))
        jnet = JStyleNet(clf.config)
        for T in (64, 37):
            x = rng.normal(size=(3, T, D)).astype(dtype)
            want = [jax.jit(lambda p, a, e=e: jnet.apply({"params": p}, a, embed_only=e))(params, x) for e in (False, True)]
            with torch.no_grad():
                got = [net(torch.from_numpy(x), embed_only=e).numpy() for e in (False, True)]
            for g, w in zip(got, want):
                assert g.shape == w.shape and _rel(g, w) < tol, (dtype.__name__, T, _rel(g, w))
    module, sd = to_torch(clf)
    back = from_torch(sd, clf.config, like=clf)
    assert back.labels == clf.labels and all(
        np.array_equal(np.asarray(a), np.asarray(b))
        for a, b in zip(jax.tree_util.tree_leaves(back.params), jax.tree_util.tree_leaves(clf.params)))
    with pytest.raises(TypeError, match="needs like="):
        from_torch(sd, clf.config)


def test_torch_transfer_matches_jax_transfer_with_either_rule_of_dials(bundled, x64):
    """``transfer_module``: the window-level transfer in torch (the generator, the manifold's decoder and f_δ
    twins, the statistics) gives :func:`jaxcontact.transfer.transfer`'s features, hip and latent on bundled
    walks, for two sets of weights at once (a batch of two pairs with weight tensors), to 1e-10 in float64
    with the paper's code dials, and to 1e-5 in float32 and 1e-10 in float64 with the bundled file's own (the
    slow part of the hip from the content's towards the trajectory motion's, the gaits registered in time
    through f_δ before they are blended; both sets of weights re-time, which the test checks), and in float64
    with the ``"gait"`` style dial and the generator's own slow part (``"path"``) besides."""
    import jaxcontact as jc
    from jaxcontact.fdelta import probability
    from jaxcontact.torch import transfer_module
    from jaxcontact.torch.generator import Transfer
    from jaxcontact.transfer import gait_phase, transfer
    from jaxcontact.transfer.api import TIMING_MIN_AMPLITUDE

    assert (bundled.rules.trajectory_dial, bundled.rules.contact_dial, bundled.rules.style_dial) == ("anchored", "timing", "code")
    J = bundled.manifold.num_joints
    names = ("dataset-2_walk_normal_001", "dataset-2_walk_exhausted_005", "dataset-2_walk_elderly_012")
    from helpers import CLIPS

    clips = [jc.encode_motion(jc.load_bvh(CLIPS / f"{n}.bvh.gz"), bundled.manifold.profile) for n in names]
    win = lambda c, a: (np.asarray(c.features[a : a + 64]).reshape(64, J, 12), np.asarray(c.hip[a : a + 64]))  # noqa: E731
    motions = [win(clips[0], 10), win(clips[1], 20), win(clips[2], 5)]  # content, style, contact and trajectory
    run = jax.jit(transfer)
    pair = lambda m: tuple(torch.from_numpy(np.stack([a, a])) for a in m)  # noqa: E731
    # the paper's rule in float64 (the two agree but for rounding), the file's own in float32 too
    for model, weights, dtypes in ((bundled.with_dials("code", "code"), [[1.0, 0.0, 0.0], [0.5, 0.25, 0.75]], (np.float64,)),
                                   (bundled, [[1.0, 0.6, 0.3], [0.5, 0.25, 1.0]], (np.float32, np.float64)),
                                   (bundled.with_dials("path", style="gait"), [[1.0, 0.6, 0.3], [0.5, 0.25, 1.0]],
                                    (np.float64,))):
        weights = np.array(weights)
        for dtype in dtypes:
            tol, tdt = (1e-5, torch.float32) if dtype == np.float32 else (1e-10, torch.float64)
            ms = [tuple(a.astype(dtype) for a in m) for m in motions]
            want = [run(model, ms[0], ms[1], ms[2], ms[2], style_weight=w[0], contact_weight=w[1], trajectory_weight=w[2])
                    for w in weights]
            with torch.no_grad():
                y, H, z = transfer_module(model, tdt)(pair(ms[0]), pair(ms[1]), pair(ms[2]), pair(ms[2]),
                                                      *(torch.from_numpy(weights[:, i].astype(dtype)) for i in range(3)))
            for k, w in enumerate(want):
                for got, ref in ((y[k], w.features), (H[k], w.hip), (z[k], w.z)):
                    assert got.dtype == tdt and got.shape == ref.shape and _rel(got.numpy(), ref) < tol, (
                        model.rules.contact_dial, dtype.__name__, k)
            if model.rules.style_dial == "gait":  # the style dial moved the hip: it re-timed a gait, not fell back
                plain = [run(model.with_dials(style="code"), ms[0], ms[1], ms[2], ms[2], style_weight=w[0],
                             contact_weight=w[1], trajectory_weight=w[2]).hip for w in weights]
                assert min(_rel(np.asarray(a.hip), np.asarray(b)) for a, b in zip(want, plain)) > 1e-2
            if model.rules.contact_dial == "timing" and dtype == np.float32 and model.rules.style_dial == "code":
                # H₀ (the hip before the contact dial moves it: the same program at contact weight 0) and the
                # contact motion's hip both show a gait of at least a cycle, so the timing rule re-times
                # rather than falling back to the gait rule
                H0 = [run(model, ms[0], ms[1], ms[2], ms[2], style_weight=w[0], contact_weight=0.0 * w[1],
                          trajectory_weight=0.0 * w[2]).hip for w in weights]
                phase, amplitude = jax.jit(lambda h: gait_phase(probability(model.fdelta, h)))(
                    jnp.stack([*H0, jnp.asarray(ms[2][1])]))
                assert float(amplitude.min()) > TIMING_MIN_AMPLITUDE and float((phase[:, -1] - phase[:, 0]).min()) >= 2 * np.pi
    with pytest.raises(ValueError, match="reads the gait through f_δ: pass fdelta"):
        Transfer(*(None,) * 7, contact_dial="timing")
    with pytest.raises(ValueError, match="'gait' style dial reads the gait through f_δ: pass fdelta"):
        Transfer(*(None,) * 7, style_dial="gait")
    for change in ({"content_detail": 0.5}, {"style_limbs": "walking"}):  # refused, not dropped
        with pytest.raises(ValueError, match="the torch twin's transfer has no content detail and styles the limbs"):
            transfer_module(model.with_rules(model.rules.replace(**change)))
    tm = transfer_module(model)
    c = pair(motions[0])
    with pytest.raises(ValueError, match=r"the style windows have 32 frames, the content's 64"):
        tm(c, tuple(a[:, :32] for a in c))
    with pytest.raises(ValueError, match=r"the content windows' hip must be \(2, 64, 3\), got \(2, 64, 2\)"):
        tm((c[0], c[1][..., :2]), c)
    with pytest.raises(ValueError, match="multiple of 8 frames, got 60"):
        tm(tuple(a[:, :60] for a in c), c)
