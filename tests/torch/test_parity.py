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


def test_exported_files_load_in_plain_torch_and_match_the_jax_models(tmp_path, capsys):
    """``export-torch``: TorchScript (``.pt``) and torch.export (``.pt2``) files of f_δ and the manifold's
    decoder, loaded by plain torch in a process that never imports this package, give the JAX models' outputs
    on a bundled walk at lengths they were not made with (150 frames for f_δ, 100 for the decoder; traced at
    64), the ``.pt2`` ones at a batch of 1 as well; the programs' frame ranges are f_δ's (its first convolution
    pads 5 frames each side by reflection, so at least 6) and the manifold's (at most its 256 positions); the
    state dict comes back as the same model, and a frame-level latent's program shares the hip's length."""
    import subprocess
    import sys

    from helpers import CLIPS

    from jaxcontact.cli import main
    from jaxcontact.io.bvh import load_bvh
    from jaxcontact.representation.clip import encode_motion
    from jaxcontact.torch import exported_program

    for model in ("fdelta", "manifold"):
        assert main(["export-torch", model, "-o", str(tmp_path / f"{model}.pt")]
                    + (["--state-dict", str(tmp_path / "sd.pt")] if model == "manifold" else [])) == 0
        capsys.readouterr()
        assert main(["export-torch", model, "-o", str(tmp_path / f"{model}.pt2")]) == 0
        assert ("T from 6 to any;" if model == "fdelta" else f"T from 2 to {M.load().config.max_frames};") in capsys.readouterr().out
    assert main(["export-torch", "fdelta", "-o", str(tmp_path / "f.onnx")]) == 2 and not (tmp_path / "f.onnx").exists()
    fmodel, mmodel = FD.load(), M.load()
    clip = encode_motion(load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"), mmodel.profile)
    hip = np.concatenate([clip.hip[None, :150], clip.hip[None, 10:160]]).astype(np.float32)  # a batch of 2
    z = np.asarray(M.encode(mmodel, clip.features[None, :100], clip.hip[None, :100])[0])
    np.save(tmp_path / "hip.npy", hip)
    np.save(tmp_path / "z.npy", z)
    code = ("import sys, numpy as np, torch; d = sys.argv[1]; h = torch.from_numpy(np.load(d + '/hip.npy')); "
            "z = torch.from_numpy(np.load(d + '/z.npy'))\n"
            "for kind, load in (('pt', torch.jit.load), ('pt2', lambda p: torch.export.load(p).module())):\n"
            "    f, m = load(d + '/fdelta.' + kind), load(d + '/manifold.' + kind)\n"
            "    np.save(d + '/p_' + kind + '.npy', f(h).detach().numpy())\n"
            "    np.save(d + '/x_' + kind + '.npy', m(z, h[:1, :100]).detach().numpy())\n"
            "np.save(d + '/p1.npy', f(h[1:]).detach().numpy())\n"
            "print('jaxcontact' in sys.modules)")
    out = subprocess.run([sys.executable, "-W", "ignore", "-c", code, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "False", out.stderr
    want_p = np.asarray(FD.hard_probability(fmodel, hip))
    want_x = np.asarray(M.decode(mmodel, z, clip.hip[None, :100]))
    for kind in ("pt", "pt2"):
        assert np.abs(np.load(tmp_path / f"p_{kind}.npy") - want_p).max() < 1e-5, kind
        assert _rel(np.load(tmp_path / f"x_{kind}.npy"), want_x) < 1e-5, kind
    assert np.abs(np.load(tmp_path / "p1.npy") - want_p[1:]).max() < 1e-5
    # the state dict comes back as the same model
    assert main(["import-torch", str(tmp_path / "sd.pt"), "-o", str(tmp_path / "back.msgpack")]) == 0
    back = M.load(tmp_path / "back.msgpack")
    assert all(np.array_equal(np.asarray(a), np.asarray(b))
               for a, b in zip(jax.tree_util.tree_leaves(back.params), jax.tree_util.tree_leaves(mmodel.params)))
    # a frame-level latent (T, 8) shares the hip's frame count, whatever the length
    cfg = MANIFOLD_CONFIGS["tiny-frame"]
    small = dataclasses.replace(mmodel, config=cfg, params=_manifold_params(cfg, np.float32))
    program = exported_program(small).module()
    rng = np.random.default_rng(1)
    zf, hf = rng.normal(size=(3, 41, cfg.frame_latent)).astype(np.float32), rng.normal(size=(3, 41, 3)).astype(np.float32)
    got = program(torch.from_numpy(zf), torch.from_numpy(hf)).detach().numpy()
    assert _rel(got, np.asarray(M.decode(small, zf, hf))) < 1e-5
