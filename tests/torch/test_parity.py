"""The torch twins against the Flax models: forward outputs (float32 and float64), weights both ways for
every configuration, gradients of the manifold's loss, one AdamW step, and the exported TorchScript and torch.export files.
Skipped, with a message, only where PyTorch is not installed."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="PyTorch is not installed (pip install -e '.[torch]')")

from helpers import fresh_params  # noqa: E402

from jaxcontact import fdelta as FD  # noqa: E402
from jaxcontact import manifold as M  # noqa: E402
from jaxcontact.fdelta import CONFIGS as FCONFIGS  # noqa: E402
from jaxcontact.fdelta.model import init_params as fdelta_init  # noqa: E402
from jaxcontact.manifold import CONFIGS as MCONFIGS  # noqa: E402
from jaxcontact.manifold.losses import manifold_loss as jax_manifold_loss  # noqa: E402
from jaxcontact.manifold.model import init_params as manifold_init  # noqa: E402
from jaxcontact.manifold.model import param_template as manifold_template  # noqa: E402
from jaxcontact.nn.contact_net import ContactNet as JContactNet  # noqa: E402
from jaxcontact.nn.manifold import Manifold as JManifold  # noqa: E402
from jaxcontact.torch import flax_to_state_dict, from_torch, state_dict_to_flax, to_torch  # noqa: E402
from jaxcontact.torch.nets import ContactNet, Manifold  # noqa: E402
from jaxcontact.torch.representation import manifold_loss as torch_manifold_loss  # noqa: E402

J = 21
TINY = MCONFIGS["tiny"].model
MANIFOLD_CONFIGS = {
    "tiny-sequence": TINY,
    "tiny-frame": dataclasses.replace(TINY, variant="frame"),
    "tiny-nohip": dataclasses.replace(TINY, variant="nohip"),
    "unet-4-layers-hip-encoder": dataclasses.replace(TINY, encoder_layers=4, decoder_layers=3, encoder_uses_hip=True),
    "no-skips": dataclasses.replace(TINY, encoder_layers=3, decoder_layers=2, skip_connections=False),
}


def _rel(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.abs(a - b).max() / max(1.0, np.abs(b).max())


def _manifold_params(cfg, dtype):
    """Random parameters of every leaf, biases and norm scales included (Flax's init leaves biases at 0, which
    would hide a bias put in the wrong place), without compiling the network's init."""
    return fresh_params(jax.tree_util.tree_map(lambda t: jax.ShapeDtypeStruct(t.shape, dtype),
                                               manifold_template(cfg, J)), 3, spread=0.1)


def _jax_round_trip(net, params, x, h):
    """μ, log σ², z = μ + 0.3 and D(z, h), in one compiled program (eager Flax dispatches op by op)."""

    def f(p, a, b):
        mu, lv = net.apply({"params": p}, a, b, method=JManifold.encode)
        z = mu + 0.3
        return mu, lv, z, net.apply({"params": p}, z, b, method=JManifold.decode)

    return jax.jit(f)(params, jnp.asarray(x), jnp.asarray(h))


@pytest.mark.parametrize("name", sorted(MANIFOLD_CONFIGS) + ["bundled"])
def test_manifold_forward_and_weights_both_ways(name, x64):
    cfg = M.load().config if name == "bundled" else MANIFOLD_CONFIGS[name]
    rng = np.random.default_rng(0)
    T = 37  # odd, and not the training window
    for dtype, tol, tdt in ((np.float32, 1e-5, torch.float32), (np.float64, 1e-10, torch.float64)):
        params = (jax.tree_util.tree_map(lambda a: np.asarray(a, dtype), M.load().params) if name == "bundled"
                  else _manifold_params(cfg, dtype))
        sd = flax_to_state_dict(params)
        net = Manifold(cfg, 12 * J).to(tdt).eval()
        net.load_state_dict(sd)  # strict: every name and shape matches the torch layout
        x = rng.normal(size=(2, T, 12 * J)).astype(dtype)
        h = rng.normal(size=(2, T, 3)).astype(dtype)
        jnet = JManifold(cfg, 12 * J)
        mu, lv, z, y = _jax_round_trip(jnet, params, x, h)
        with torch.no_grad():
            tmu, tlv = net.encode(torch.from_numpy(x), torch.from_numpy(h))
            ty = net.decode(torch.from_numpy(np.array(z)), torch.from_numpy(h))
        assert _rel(tmu, mu) < tol and _rel(tlv, lv) < tol and _rel(ty, y) < tol, (name, dtype)
        back = state_dict_to_flax(net.state_dict(), params)
        for a, b in zip(jax.tree_util.tree_leaves(back), jax.tree_util.tree_leaves(params)):
            assert a.dtype == b.dtype and np.array_equal(a, b)


@pytest.mark.parametrize("name", sorted(FCONFIGS))
def test_fdelta_forward_and_weights_both_ways(name, x64):
    cfg = FCONFIGS[name].model
    for dtype, tol, tdt in ((np.float32, 1e-5, torch.float32), (np.float64, 1e-10, torch.float64)):
        params = jax.tree_util.tree_map(lambda a: np.asarray(a, dtype), fdelta_init(cfg, jax.random.PRNGKey(1)))
        net = ContactNet(cfg).to(tdt).eval()
        net.load_state_dict(flax_to_state_dict(params))
        h = np.random.default_rng(1).normal(size=(3, 45, 3)).astype(dtype)
        want = JContactNet(cfg).apply({"params": params}, jnp.asarray(h))
        with torch.no_grad():
            got = net(torch.from_numpy(h))
        assert _rel(got, want) < tol
        back = state_dict_to_flax(net.state_dict(), params)
        assert all(np.array_equal(a, b) for a, b in zip(jax.tree_util.tree_leaves(back), jax.tree_util.tree_leaves(params)))


def test_bundled_models_round_trip_through_to_torch_and_from_torch():
    for model in (FD.load(), M.load()):
        module, sd = to_torch(model)
        back = from_torch(sd, model.config, like=model)
        for a, b in zip(jax.tree_util.tree_leaves(back.params), jax.tree_util.tree_leaves(model.params)):
            assert np.array_equal(np.asarray(a), np.asarray(b))
    with pytest.raises(KeyError, match=r"has no 'conv_in\.(bias|weight)'"):
        state_dict_to_flax({}, FD.load().params)


def test_manifold_loss_gradients_and_one_adamw_step_agree():
    """The manifold's loss with every term on (β-VAE, integrated velocity, foot contact; the bundled model's
    statistics, a tiny network) on the same batch and noise: loss, gradients of every parameter, and the
    parameters after one AdamW step."""
    import optax

    bundled = M.load()
    cfg = dataclasses.replace(TINY, velocity_integral_weight=0.02, foot_contact_weight=0.5, beta=0.1)
    model = dataclasses.replace(bundled, config=cfg, params=manifold_init(cfg, J, jax.random.PRNGKey(5)))
    net = JManifold(cfg, 12 * J)
    rng = np.random.default_rng(2)
    B, T = 2, 32
    x = rng.normal(size=(B, T, 12 * J)).astype(np.float32)
    h = rng.normal(size=(B, T, 3)).astype(np.float32)
    stats = (np.asarray(model.feature_mean), np.asarray(model.feature_std), np.asarray(model.hip_std))
    feet, eps_v = model.feet(), 0.5
    key = jax.random.PRNGKey(7)
    lf = jax_manifold_loss(net, cfg, stats, feet, eps_v)
    (loss, aux), g = jax.jit(jax.value_and_grad(lf, has_aux=True))(model.params, {"x": x, "h": h}, key)
    k_z, _ = jax.random.split(key)  # the loss's own noise, drawn as it draws it
    eps = np.asarray(jax.random.normal(k_z, (B,) + model.latent_shape(T)))

    tnet, _ = to_torch(model)
    tnet.train()
    ts = tuple(torch.from_numpy(np.array(s)) for s in stats)
    tl, taux = torch_manifold_loss(tnet, cfg, *(torch.from_numpy(np.array(a)) for a in (x, h, eps)), ts, feet, eps_v)
    tl.backward()
    assert abs(float(tl.detach()) - float(loss)) < 1e-5 * max(1.0, abs(float(loss)))
    tg = {k: p.grad.numpy() for k, p in tnet.named_parameters()}
    for k, v in flax_to_state_dict(g).items():
        assert np.abs(tg[k] - v.numpy()).max() <= 1e-4 * max(np.abs(v.numpy()).max(), 1e-6), k

    lr, wd = 1e-3, 1e-2
    tx = optax.adamw(lr, weight_decay=wd)
    new = jax.jit(lambda p, g: optax.apply_updates(p, tx.update(g, tx.init(p), p)[0]))(model.params, g)
    # the same state: the same gradients (JAX's, whose agreement with torch's is checked above; on the first
    # step Adam divides each gradient by its own magnitude, which turns float32 noise in gradients near zero
    # into whole steps of the learning rate)
    jg = flax_to_state_dict(g)
    for k, p in tnet.named_parameters():
        p.grad = jg[k].clone()
    opt = torch.optim.AdamW(tnet.parameters(), lr=lr, weight_decay=wd)
    opt.step()
    tnew = dict(tnet.named_parameters())
    for k, v in flax_to_state_dict(new).items():
        assert np.abs(tnew[k].detach().numpy() - v.numpy()).max() < 1e-5, k


def test_exported_files_load_in_plain_torch_and_match_the_jax_models(tmp_path):
    import subprocess
    import sys

    from helpers import CLIPS

    from jaxcontact.cli import main
    from jaxcontact.io.bvh import load_bvh
    from jaxcontact.representation.clip import encode_motion

    f_path, m_path = tmp_path / "fdelta.pt", tmp_path / "manifold.pt"
    assert main(["export-torch", "fdelta", "-o", str(f_path)]) == 0
    assert main(["export-torch", "manifold", "-o", str(m_path), "--state-dict", str(tmp_path / "sd.pt")]) == 0
    fmodel, mmodel = FD.load(), M.load()
    clip = encode_motion(load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"), mmodel.profile)
    hip = clip.hip[None, :150].astype(np.float32)  # 150 frames: not the 64 the files were traced with
    z = np.asarray(M.encode(mmodel, clip.features[None, :64], clip.hip[None, :64])[0])
    want_p = np.asarray(FD.hard_probability(fmodel, hip))
    want_x = np.asarray(M.decode(mmodel, z, clip.hip[None, :64]))
    got_p = torch.jit.load(str(f_path))(torch.from_numpy(np.array(hip))).detach().numpy()
    got_x = torch.jit.load(str(m_path))(torch.from_numpy(np.array(z)), torch.from_numpy(clip.hip[None, :64].astype(np.float32))).detach().numpy()
    assert np.abs(got_p - want_p).max() < 1e-5 and _rel(got_x, want_x) < 1e-5
    # plain torch, in a process that never imports this package
    code = ("import sys, torch; f = torch.jit.load(sys.argv[1]); p = f(torch.zeros(2, 30, 3)); "
            "assert p.shape == (2, 30, 2) and 'jaxcontact' not in sys.modules; print('ok')")
    out = subprocess.run([sys.executable, "-c", code, str(f_path)], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "ok", out.stderr
    # and the state dict comes back as the same model
    assert main(["import-torch", str(tmp_path / "sd.pt"), "-o", str(tmp_path / "back.msgpack")]) == 0
    back = M.load(tmp_path / "back.msgpack")
    assert all(np.array_equal(np.asarray(a), np.asarray(b))
               for a, b in zip(jax.tree_util.tree_leaves(back.params), jax.tree_util.tree_leaves(mmodel.params)))


def test_torch_export_programs_take_any_batch_and_length_and_match_the_jax_models(tmp_path):
    """``export-torch -o X.pt2``: torch.export programs with the batch and the frames dynamic, loaded by plain
    torch in a process that never imports this package, give the JAX models' outputs on a bundled walk at a
    batch size and lengths they were not exported with; their frame ranges are f_δ's (its first convolution
    pads 5 frames each side by reflection, so at least 6) and the manifold's (at most its 256 positions)."""
    import subprocess
    import sys

    from helpers import CLIPS

    from jaxcontact.cli import main
    from jaxcontact.io.bvh import load_bvh
    from jaxcontact.representation.clip import encode_motion
    from jaxcontact.torch import exported_program, frame_range

    f_path, m_path = tmp_path / "fdelta.pt2", tmp_path / "manifold.pt2"
    assert main(["export-torch", "fdelta", "-o", str(f_path)]) == 0
    assert main(["export-torch", "manifold", "-o", str(m_path)]) == 0
    assert main(["export-torch", "fdelta", "-o", str(tmp_path / "f.onnx")]) == 2 and not (tmp_path / "f.onnx").exists()
    fmodel, mmodel = FD.load(), M.load()
    clip = encode_motion(load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"), mmodel.profile)
    hip = clip.hip[None, :150].astype(np.float32)
    z = np.asarray(M.encode(mmodel, clip.features[None, :100], clip.hip[None, :100])[0])
    np.save(tmp_path / "hip.npy", hip)
    np.save(tmp_path / "z.npy", z)
    code = ("import sys, numpy as np, torch; d = sys.argv[1]; f = torch.export.load(d + '/fdelta.pt2').module(); "
            "m = torch.export.load(d + '/manifold.pt2').module(); h = torch.from_numpy(np.load(d + '/hip.npy')); "
            "np.save(d + '/p.npy', f(h).detach().numpy()); "
            "np.save(d + '/x.npy', m(torch.from_numpy(np.load(d + '/z.npy')), h[:, :100]).detach().numpy()); "
            "print('jaxcontact' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "False", out.stderr
    want_p = np.asarray(FD.hard_probability(fmodel, hip))
    want_x = np.asarray(M.decode(mmodel, z, clip.hip[None, :100]))
    assert np.abs(np.load(tmp_path / "p.npy") - want_p).max() < 1e-5 and _rel(np.load(tmp_path / "x.npy"), want_x) < 1e-5
    assert frame_range(torch.export.load(str(f_path))) == (6, None)
    assert frame_range(torch.export.load(str(m_path))) == (2, mmodel.config.max_frames)
    # a frame-level latent (T, 8) shares the hip's frame count, whatever the length
    cfg = MANIFOLD_CONFIGS["tiny-frame"]
    small = dataclasses.replace(mmodel, config=cfg, params=_manifold_params(cfg, np.float32))
    program = exported_program(small).module()
    rng = np.random.default_rng(1)
    zf, hf = rng.normal(size=(3, 41, cfg.frame_latent)).astype(np.float32), rng.normal(size=(3, 41, 3)).astype(np.float32)
    got = program(torch.from_numpy(zf), torch.from_numpy(hf)).detach().numpy()
    assert _rel(got, np.asarray(M.decode(small, zf, hf))) < 1e-5
