"""The style-transfer generator: hiding the hip, the loss terms against hand values, frozen parts, dials,
vmap and gradients. A tiny, freshly initialised generator on the bundled manifold and f_δ keeps it fast."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS, count_compiles, fresh_params, tree_allclose

import jaxcontact as jc
from jaxcontact import fdelta as FD
from jaxcontact import manifold as M
from jaxcontact.core import rotations as rot
from jaxcontact.io.bvh import load_bvh
from jaxcontact.representation.clip import encode_motion
from jaxcontact.transfer import CONFIGS, LossWeights, TransferModel, foot_slide, gram, ground_path, hide_root, transfer_loss
from jaxcontact.transfer.api import transfer, transfer_clip
from jaxcontact.transfer.model import contact_code, encoder_stats, param_template, skeleton_graph, style_codes

WALK = CLIPS / "dataset-2_walk_normal_001.bvh.gz"


@pytest.fixture(scope="module")
def tiny():
    m, f = M.load(), FD.load()
    clip = encode_motion(load_bvh(WALK), m.profile)
    cfg = dataclasses.replace(CONFIGS["tiny"].model, latent_tokens=m.latent_shape(64)[0], latent_width=m.latent_shape(64)[1])
    graph = skeleton_graph(m.skeleton, m.profile)
    mean, std = encoder_stats(clip.features[None, :256])
    params = fresh_params(param_template(cfg, graph, m.num_joints, 64), 1)
    return TransferModel(cfg, params, mean, std, m, f, graph), clip


def _norm(model, features, hip):
    m = model.manifold
    return (jnp.asarray(features) - m.feature_mean) / m.feature_std, jnp.asarray(hip) / m.hip_std


def test_gram_and_ground_path_by_hand():
    F = jnp.array([[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_allclose(gram(F), [[5.0, 7.0], [7.0, 10.0]])  # (1·1 + 3·3) / 2, (1·2 + 3·4) / 2, ...
    # 2 cm per frame forward, no turning: z = 2t cm (in metres, then in the default 10 cm), x = 0, heading 0
    hip = jnp.zeros((1, 5, 3)).at[..., 1].set(2.0)
    np.testing.assert_allclose(ground_path(hip, 100.0)[0], np.stack([np.zeros(5), 0.02 * np.arange(5), np.zeros(5)], 1), atol=1e-7)
    np.testing.assert_allclose(ground_path(hip)[0, :, 1], 0.2 * np.arange(5), atol=1e-6)
    # turn a quarter each frame: heading 0, π/2, π, ...; the first step goes +z, the second +x
    hip = jnp.array([[[0.0, 100.0, np.pi / 2]] * 3])
    g = np.asarray(ground_path(hip, 100.0)[0])
    np.testing.assert_allclose(g[:, :2], [[0, 0], [0, 1], [1, 1]], atol=1e-6)
    np.testing.assert_allclose(g[:, 2], [0, np.pi / 2, np.pi], atol=1e-6)


def test_foot_slide_by_hand():
    """L_foot (the departure): Fv's weights from the reference heights, the output's horizontal steps."""
    p = np.zeros((3, 2, 3))
    p[:, 0, 0] = [0.0, 3.0, 3.0]  # joint 0: 3 cm along x, then still
    p[:, 1, 2] = [0.0, 0.0, 4.0]  # joint 1: still, then 4 cm along z
    p[:, :, 1] = 40.0  # the output's own height does not matter
    ref = np.array([[0.0, 2.5], [0.0, 0.0], [2.5, 1.25]])  # reference heights (cm) per frame and joint
    # weights 2 − 2^(h̄/2.5): joint 0 frames (0,1) h̄ 0 → 1, (1,2) h̄ 1.25 → 2 − √2; joint 1 h̄ 1.25 → 2 − √2, h̄ 0.625 → 2 − 2^¼
    want = (3.0 * 1.0 + 0.0 + 0.0 + 4.0 * (2 - 2 ** 0.25)) / 4
    got = foot_slide(jnp.asarray(p), jnp.asarray(ref))
    assert abs(float(got) - want) < 1e-4
    g_p, g_h = jax.grad(foot_slide, argnums=(0, 1))(jnp.asarray(p, jnp.float32), jnp.asarray(ref, jnp.float32))
    assert np.all(np.isfinite(g_p)) and np.abs(g_p).max() > 0.1 and np.abs(g_h).max() == 0  # none into the reference
    assert abs(float(g_p[1, 0, 0]) - (1.0 / 4)) < 1e-3  # ∂/∂x of joint 0 at frame 1: +1 · w / 4 (its next step is 0)


def test_hide_root_by_hand():
    f = np.zeros((3, 2, 12), np.float32)
    f[:, 0, 0:3] = [[0, 90, 0], [1, 91, 0], [2, 90, 0]]  # the hip sways and bobs
    f[:, 1, 0:3] = [[10, 50, 0], [11, 51, 1], [12, 50, 3]]
    f[:, :, 3:6] = 7.0  # travel in the velocities: replaced
    f[:, :, 6:12] = 0.5
    h = np.asarray(hide_root(f))
    np.testing.assert_array_equal(h[:, 0, 0:6], 0)
    np.testing.assert_array_equal(h[:, 1, 0:3], [[10, -40, 0], [10, -40, 1], [10, -40, 3]])
    np.testing.assert_array_equal(h[:, 1, 3:6], [[0, 0, 1], [0, 0, 2], [0, 0, 2]])  # last frame repeats
    np.testing.assert_array_equal(h[..., 6:12], 0.5)


def _moved_root(motion, shift_fn, yaw):
    """The same motion with the root's translation changed by ``shift_fn(t)`` and a constant heading turn."""
    q = rot.np_from_euler(np.array([0.0, yaw, 0.0]), "XYZ")
    r = np.array(motion.rotations, np.float64)
    t = np.array(motion.translations, np.float64)
    qq = np.broadcast_to(q, (len(r), 4))
    r[:, 0] = rot.np_mul(qq, r[:, 0])
    t[:, 0] = rot.np_rotate(qq, t[:, 0]) + shift_fn(np.arange(len(t)))
    return motion.replace(rotations=r, translations=t)


def test_graph_codes_ignore_the_root_path(tiny):
    model, clip = tiny
    m = model.manifold
    raw = load_bvh(WALK)
    sway = lambda t: np.stack([8 * np.sin(t / 9.0), 5.0 + 0 * t, 0.4 * t + 3 * np.sin(t / 5.0)], 1)  # noqa: E731
    moved = encode_motion(_moved_root(raw, sway, 0.7), m.profile)
    a = _norm(model, clip.features[None, :64], clip.hip[None, :64])[0]
    b = _norm(model, moved.features[None, :64], moved.hip[None, :64])[0]
    assert np.abs(np.asarray(a - b)[..., 3:6]).max() > 0.1  # the raw velocities do differ (the test has teeth)
    codes = jax.jit(lambda x: (contact_code(model, x), style_codes(model, x)))
    tree_allclose(codes(a), codes(b), atol=2e-4)


def test_vmap_over_pairs_equals_single_calls_and_all_weights_zero_ignore_the_others(tiny):
    model, clip = tiny
    starts = np.arange(8) * 20
    f = np.stack([clip.features[s : s + 64] for s in starts])
    h = np.stack([clip.hip[s : s + 64] for s in starts])
    fs, hs = f[::-1].copy(), h[::-1].copy()
    w = jnp.linspace(0.0, 1.0, 8)
    batched = jax.jit(jax.vmap(lambda a, b, c, d, ws: transfer(model, (a, b), (c, d), style_weight=ws,
                                                               contact_weight=ws, trajectory_weight=ws)))(f, h, fs, hs, w)
    one = jax.jit(lambda a, b, c, d, ws: transfer(model, (a, b), (c, d), style_weight=ws, contact_weight=ws,
                                                  trajectory_weight=ws))
    for i in range(8):
        single = one(f[i], h[i], fs[i], hs[i], w[i])
        tree_allclose(jax.tree_util.tree_map(lambda a: a[i], batched), single, atol=2e-4, rtol=1e-4)
    # at weight 0 the other motion does not matter
    a0 = one(f[0], h[0], fs[0], hs[0], 0.0)
    b0 = one(f[0], h[0], fs[3], hs[3], 0.0)
    tree_allclose(a0, b0, atol=1e-5)


def test_grad_of_joint_positions_wrt_the_contents_local_rotations(tiny):
    from jaxcontact.core.skeleton import forward_kinematics
    from jaxcontact.representation.features import encode, joint_index

    model, clip = tiny
    m = model.manifold
    mot = clip.motion
    idx = joint_index(mot.skeleton, clip.profile)
    lq = jnp.asarray(mot.rotations[:64], jnp.float32)
    lt = jnp.asarray(mot.translations[:64], jnp.float32)
    style = (clip.features[100:164], clip.hip[100:164])

    def objective(lq):
        gq, gp = forward_kinematics(mot.skeleton.parents, lq, lt)
        enc = encode(gq, gp, idx)
        out = transfer(model, (enc.features, enc.hip), style, style_weight=0.5)
        pos = M.animate(m, out.features, out.hip, rules=jc.InferenceRules(mode="rotation"))
        return pos[40, m.feet()[0], 1] + pos[20, 5, 0]

    g = jax.jit(jax.grad(objective))(lq)
    assert np.all(np.isfinite(np.asarray(g))) and float(jnp.abs(g).max()) > 0


def test_transfer_clip_any_length_and_errors(tiny):
    model, clip = tiny
    F = 150  # not a multiple of the window: cross-faded windows
    feats, hip = transfer_clip(model, (clip.features[:F], clip.hip[:F]), (clip.features[50:], clip.hip[50:]))
    assert feats.shape == (F, 21, 12) and hip.shape == (F, 3) and np.isfinite(feats).all()
    # called eagerly, transfer runs the program transfer_clip compiled for these shapes, whatever the weights
    c, s = (clip.features[:64], clip.hip[:64]), (clip.features[50:114], clip.hip[50:114])
    with count_compiles() as n:
        outs = [transfer(model, c, s, s, s, style_weight=w, contact_weight=0.0, trajectory_weight=0.0) for w in (0.25, 0.75)]
    assert n[0] == 0 and np.abs(np.asarray(outs[0].features) - np.asarray(outs[1].features)).max() > 1e-3
    with pytest.raises(ValueError, match="style_weight must be in"):
        transfer_clip(model, (clip.features, clip.hip), (clip.features, clip.hip), style_weight=1.5)
    with pytest.raises(ValueError, match="trajectory_weight must be in"):
        transfer(model, c, s, trajectory_weight=-0.25)
    with pytest.raises(TypeError, match="contact_weight must be a number, got ArrayImpl"):
        transfer_clip(model, (clip.features, clip.hip), (clip.features, clip.hip), contact_weight=jnp.float32(0.5))
    with pytest.raises(ValueError, match="fewer than the model's 64-frame window"):
        transfer_clip(model, (clip.features, clip.hip), (clip.features[:40], clip.hip[:40]))
    with pytest.raises(ValueError, match="multiple of 8"):
        transfer(model, (clip.features[:60], clip.hip[:60]), (clip.features[:60], clip.hip[:60]))


def test_hip_residual_head_adds_the_trajectory_motions_hip(tiny):
    """The ``hip_residual`` departure: with its head at zero, H is the trajectory motion's hip (lerped with
    the trajectory dial, worked out here with numpy), and the loss's hip terms vanish (to rounding). Without the base the
    generator refuses."""
    model, clip = tiny
    cfg = dataclasses.replace(model.config, hip_residual=True)
    params = {**model.params, "hip_head": jax.tree_util.tree_map(jnp.zeros_like, model.params["hip_head"])}
    res = dataclasses.replace(model, config=cfg, params=params)
    a, b = (clip.features[:64], clip.hip[:64]), (clip.features[100:164], clip.hip[100:164])
    w = 0.3  # both motions' hips in the mix
    H = np.asarray(jax.jit(transfer)(res, a, b, style_weight=0.7, contact_weight=0.2, trajectory_weight=w).hip)  # 3 s, eager 12
    want = (1 - w) * np.asarray(a[1], np.float64) + w * np.asarray(b[1], np.float64)
    assert np.abs(H - want).max() < 1e-5 * max(1.0, np.abs(want).max())
    assert np.abs(want - np.asarray(a[1])).max() > 1e-2  # and the mix is not the content's hip alone
    x, h = _norm(model, clip.features[:128].reshape(2, 64, 21, 12), clip.hip[:128].reshape(2, 64, 3))
    # compiled (8 s) rather than eager (18 s); XLA may fuse the two identical path integrations differently
    # with the foot-sliding, latent and self-consistency departures on, weighted 2, 3 and 4: the paper's sum
    # plus 2 L_foot + 3 L_z + 4 L_zs
    args = (params, {"x_c": x[:1], "h_c": h[:1], "x_s": x[1:], "h_s": h[1:]}, jax.random.PRNGKey(0),
            dataclasses.replace(res, params=None))
    weights = LossWeights(foot=2.0, latent=3.0, latent_self=4.0)
    loss, aux = jax.jit(transfer_loss(weights))(*args)
    # the stacked loss (each network once per round on its inputs stacked along the batch) is the same sum:
    # a content or style input put in the wrong place of a stack would move these terms by far more
    loss_st, aux_st = jax.jit(transfer_loss(weights, stack=True))(*args)
    assert aux_st.keys() == aux.keys()
    for k in ("rec", "cyc", "style", "ctt", "foot", "latent", "latent_self"):
        assert abs(float(aux_st[k]) - float(aux[k])) < 1e-5 * float(aux[k]), k
    assert abs(float(loss_st) - float(loss)) < 1e-5 * float(loss) and float(aux_st["tj"]) < 1e-10
    assert float(aux["tj"]) < 1e-10 and float(aux["hip_rec"]) == 0.0 and float(aux["ctt"]) > 0
    paper = aux["rec"] + 0.5 * (aux["cyc"] + aux["style"] + aux["tj"] + aux["ctt"])
    extra = 2.0 * aux["foot"] + 3.0 * aux["latent"] + 4.0 * aux["latent_self"]
    assert float(aux["foot"]) > 0.01 and abs(float(loss - paper - extra)) < 1e-5 * float(loss)
    # L_z against G_ccc's and G_sss's latents (all weights 0) and the manifold's posterior means, in numpy
    c, s_ = (clip.features[:64], clip.hip[:64]), (clip.features[64:128], clip.hip[64:128])
    z_ccc, z_sss = (np.asarray(jax.jit(transfer)(res, u, v, style_weight=0.0, contact_weight=0.0, trajectory_weight=0.0).z,
                               np.float64) for u, v in ((c, s_), (s_, c)))
    mu = [np.asarray(M.encode(model.manifold, f.reshape(64, -1), hh)[0], np.float64) for f, hh in (c, s_)]
    want = np.mean((z_ccc - mu[0]) ** 2) + np.mean((z_sss - mu[1]) ** 2)
    assert want > 1e-3 and abs(float(aux["latent"]) - want) < 1e-4 * want
    # L_zs: G_scc's latent (style weight 1, the others 0) against the encoder's μ of the motion it decodes to
    out = jax.jit(transfer)(res, c, s_, style_weight=1.0, contact_weight=0.0, trajectory_weight=0.0)
    mu_out = np.asarray(M.encode(model.manifold, np.asarray(out.features).reshape(64, -1), np.asarray(out.hip))[0], np.float64)
    want_self = np.mean((np.asarray(out.z, np.float64) - mu_out) ** 2)
    assert want_self > 1e-3 and abs(float(aux["latent_self"]) - want_self) < 1e-4 * want_self
    from jaxcontact.nn.generator import Generator

    with pytest.raises(ValueError, match="needs hip_base"):
        res.net.apply({"params": params}, None, None, None, method=Generator.generate)


def _moving_average(x, n):
    """numpy's centred moving average of ``x (T, C)`` over ``n`` frames, the ends mirrored by np.pad."""
    p = n // 2
    xp = np.pad(np.asarray(x, np.float64), ((p, p), (0, 0)), mode="reflect")
    return np.stack([np.convolve(xp[:, c], np.ones(n) / n, mode="valid") for c in range(x.shape[1])], 1)


def test_slow_part_against_numpy():
    from jaxcontact.transfer import slow_part

    x = np.random.default_rng(0).normal(size=(2, 40, 3)).astype(np.float32)
    for n in (1, 5, 31):
        got = np.asarray(slow_part(x, n))
        for b in range(2):
            assert np.abs(got[b] - _moving_average(x[b], n)).max() < 1e-5, n
    # a straight ramp is its own moving average inside the window; at the ends the mirror bends it
    ramp = np.arange(40.0, dtype=np.float32)[:, None].repeat(3, 1)
    got = np.asarray(slow_part(ramp, 5))
    np.testing.assert_allclose(got[2:-2], ramp[2:-2], atol=1e-5)
    np.testing.assert_allclose(got[0], (2 + 1 + 0 + 1 + 2) / 5, atol=1e-6)  # frames -2, -1 mirror frames 2, 1
    with pytest.raises(ValueError, match="31-frame moving average needs more than 15 frames"):
        slow_part(x[:, :15], 31)


def test_path_and_gait_dials_move_one_part_of_the_hip_each(tiny):
    """The ``"path"`` trajectory dial and the ``"gait"`` contact dial (departures): the generator's codes stay
    the content's, and the hip is H₀ + w_tj·(slow(h_t) − slow(H₀)) + w_ct·(fast(h_k) − fast(H₀)), fast = 1 −
    slow, with H₀ the output at those weights 0 (worked out with numpy); the latent stays H₀'s. The paper's
    ``"code"`` dials differ."""
    model, clip = tiny
    both = model.with_dials(trajectory="path", contact="gait")
    assert both.rules.slow_frames == 31 and (model.rules.trajectory_dial, model.rules.contact_dial) == ("code", "code")
    a = (clip.features[:64], clip.hip[:64])
    k = (clip.features[120:184], clip.hip[120:184])  # the contact motion
    t = (clip.features[200:264], clip.hip[200:264])  # the trajectory motion
    run = jax.jit(lambda m, wc, wt: transfer(m, a, k, k, t, style_weight=0.6, contact_weight=wc, trajectory_weight=wt))
    zero = run(both, 0.0, 0.0)
    tree_allclose(zero, run(model, 0.0, 0.0), atol=1e-4, rtol=1e-5)  # at 0 the dials agree (to float32 rounding, cm)
    H0 = np.asarray(zero.hip, np.float64)
    slow = lambda h: _moving_average(np.asarray(h, np.float64), 31)  # noqa: E731
    for wc, wt in ((0.4, 0.0), (0.0, 1.0), (0.7, 0.3)):
        out = run(both, wc, wt)
        want = H0 + wt * (slow(t[1]) - slow(H0)) + wc * ((k[1] - slow(k[1])) - (H0 - slow(H0)))
        assert np.abs(np.asarray(out.hip) - want).max() < 1e-4 * np.abs(want).max(), (wc, wt)
        np.testing.assert_allclose(out.z, zero.z, atol=1e-6)  # the latent is the content's output's
    for dials in ({"trajectory": "path"}, {"contact": "gait"}):  # one departure alone: the other dial is the paper's
        one = model.with_dials(**dials)
        paper_wc, paper_wt = (0.5, 0.0) if "trajectory" in dials else (0.0, 0.5)
        tree_allclose(run(one, paper_wc, paper_wt), run(model, paper_wc, paper_wt), atol=1e-4, rtol=1e-5)
    assert np.abs(np.asarray(run(both, 0.0, 1.0).hip) - np.asarray(run(model, 0.0, 1.0).hip)).max() > 1e-2
    assert np.abs(np.asarray(run(both, 1.0, 0.0).hip) - np.asarray(run(model, 1.0, 0.0).hip)).max() > 1e-2
    # differentiable in the weights
    g = jax.jit(jax.grad(lambda w: jnp.sum(transfer(both, a, k, k, t, contact_weight=w, trajectory_weight=w).features[..., 0:3] ** 2)))(0.5)
    assert np.isfinite(float(g)) and float(g) != 0.0
    with pytest.raises(ValueError, match="trajectory_dial must be one of"):
        model.with_dials(trajectory="hip")
    with pytest.raises(ValueError, match="contact_dial must be one of"):
        model.with_dials(contact="path")
    with pytest.raises(ValueError, match="positive odd number"):
        model.with_dials(slow_frames=30)


def test_anchored_path_and_style_gait_on_the_bundled_generator():
    """The ``"anchored"`` trajectory dial and the ``"gait"`` style dial (departures), on real walks: anchored,
    the hip's slow part (numpy's moving average) is the content's at trajectory weight 0 and the trajectory
    motion's at 1, where ``"path"`` keeps the generator's own; the style dial at weight 0 changes nothing, at 1
    changes the gait but not the slow part (it adds no path) and keeps the content's steps (f_δ's gait phase
    of the output within a quarter cycle of the plain output's); a style motion of another cadence (the
    elderly walk at twice its stride rate) leaves the hip as it is."""
    import jaxcontact as jc
    from helpers import CLIPS

    from jaxcontact.fdelta import probability
    from jaxcontact.transfer import gait_phase

    tm = jc.load_transfer().with_dials(contact="code")
    J = tm.manifold.num_joints
    enc = lambda n: jc.encode_motion(jc.load_bvh(CLIPS / f"{n}.bvh.gz"), tm.manifold.profile)  # noqa: E731
    c, s = enc("dataset-2_walk_normal_017"), enc("dataset-2_walk_elderly_012")
    win = lambda k, a: (np.asarray(k.features[a : a + 64]).reshape(64, J, 12), np.asarray(k.hip[a : a + 64]))  # noqa: E731
    a, b, t = win(c, 40), win(s, 30), win(c, 150)
    run = jax.jit(lambda m, ws, wt: transfer(m, a, b, b, t, style_weight=ws, contact_weight=0.0, trajectory_weight=wt))
    slow = lambda h: _moving_average(np.asarray(h, np.float64), 31)  # noqa: E731
    scale = np.abs(a[1]).max()
    anchored, path = tm.with_dials(trajectory="anchored"), tm.with_dials(trajectory="path")
    H0 = np.asarray(run(path, 1.0, 0.0).hip, np.float64)  # "path" at weight 0: the generator's own hip
    h_anchored = np.asarray(run(anchored, 1.0, 0.0).hip, np.float64)
    assert np.abs(h_anchored - (H0 - slow(H0) + slow(a[1]))).max() < 1e-4 * scale  # its slow part swapped for the content's
    assert np.abs(np.asarray(run(anchored, 1.0, 1.0).hip) - (H0 - slow(H0) + slow(t[1]))).max() < 1e-4 * scale
    assert np.abs(slow(h_anchored) - slow(a[1])).max() < 0.02 * scale  # so the path is about the content's
    gap = lambda h: np.abs(slow(h) - slow(a[1])).mean()  # noqa: E731
    assert gap(h_anchored) < 0.5 * gap(H0)  # the generator's own slow part sits farther from the content's
    gait = anchored.with_dials(style="gait")
    tree_allclose(run(gait, 0.0, 0.0), run(anchored, 0.0, 0.0), atol=1e-3, rtol=1e-5)  # float32 rounding (cm)
    plain, styled = run(anchored, 1.0, 0.0), run(gait, 1.0, 0.0)
    assert np.abs(np.asarray(styled.hip) - np.asarray(plain.hip)).max() > 0.05 * scale  # the gait moved
    forward = lambda h: float(np.asarray(h)[:, 1].sum())  # noqa: E731  (cm walked forward over the window)
    assert abs(forward(plain.hip) - forward(a[1])) < 1e-3 * forward(a[1])  # anchored: the content's distance
    assert abs(forward(styled.hip) - forward(a[1])) < 1e-2 * forward(a[1])  # the style's gait added no path
    (p0, _), (p1, _) = (gait_phase(probability(tm.fdelta, jnp.asarray(o.hip))) for o in (plain, styled))
    d = np.angle(np.exp(1j * (np.asarray(p1) - np.asarray(p0))))
    assert np.abs(d).max() < np.pi / 2
    # a style motion striding twice as often (the same walk, every other frame) is another gait: left as it is
    fast_b = (np.asarray(s.features[0:128:2]).reshape(64, J, 12), 2 * np.asarray(s.hip[0:128:2]))
    quick = jax.jit(lambda m: transfer(m, a, fast_b, fast_b, t, style_weight=1.0, contact_weight=0.0,
                                       trajectory_weight=0.0))
    (pa, _), (pb, _) = (gait_phase(probability(tm.fdelta, jnp.asarray(h))) for h in (a[1], fast_b[1]))
    rates = [float(p[-1] - p[0]) for p in (pa, pb)]
    assert max(rates) > 1.25 * min(rates)  # the two cadences differ as meant
    tree_allclose(quick(gait), quick(anchored), atol=1e-3, rtol=1e-5)
    with pytest.raises(ValueError, match="style_dial must be one of"):
        tm.with_dials(style="hip")


def test_model_file_keeps_its_dials(tiny, tmp_path):
    from jaxcontact.transfer import departures, load

    model, _ = tiny
    model.with_dials("path", "gait", 15).save(tmp_path / "g.msgpack")
    back = load(tmp_path / "g.msgpack")
    assert (back.rules.trajectory_dial, back.rules.contact_dial, back.rules.slow_frames, back.rules.style_dial) == ("path", "gait", 15, "code")
    model.with_dials("anchored", style="gait").save(tmp_path / "g2.msgpack")
    back2 = load(tmp_path / "g2.msgpack")
    assert (back2.rules.trajectory_dial, back2.rules.style_dial) == ("anchored", "gait")
    assert any("from the content's own" in d for d in departures(back2))
    assert any("style weight also moves the output's gait" in d for d in departures(back2))
    got = departures(back)
    assert len(got) == 2 and "15-frame moving average" in got[0] and "the paper interpolates the trajectory code" in got[0]
    assert "what its 15-frame moving average leaves" in got[1] and "contact-timing code z_ct" in got[1]
    model.with_dials("path", "timing").save(tmp_path / "t.msgpack")
    timed = departures(load(tmp_path / "t.msgpack"))
    assert load(tmp_path / "t.msgpack").rules.contact_dial == "timing" and len(timed) == 2
    assert "registered in time by their gait phase" in timed[1] and "contact-timing code z_ct" in timed[1]
    model.save(tmp_path / "c.msgpack")
    assert load(tmp_path / "c.msgpack").rules.contact_dial == "code" and departures(load(tmp_path / "c.msgpack")) == []


def test_departures_name_the_residual_head_and_reweighted_losses():
    """The sentences the demo page and model cards show: the paper's generator has none; a residual head
    and a loss weight other than the paper's 0.5 are named with the paper's value (the path unit is an
    assumption stated elsewhere, not listed)."""
    from types import SimpleNamespace

    from jaxcontact.transfer import departures

    paper = SimpleNamespace(config=SimpleNamespace(hip_residual=False),
                            info={"loss_weights": {"cyc": 0.5, "style": 0.5, "path_unit_cm": 10.0}})
    assert departures(paper) == []
    ours = SimpleNamespace(config=SimpleNamespace(hip_residual=True),
                           info={"loss_weights": {"cyc": 0.5, "style": 100.0, "alpha_tj": 0.2, "path_unit_cm": 1.0}})
    got = departures(ours)
    assert len(got) == 2 and "correction" in got[0]
    assert got[1] == "the style loss term is weighted 100 (the paper: 0.5)"
    assert departures(SimpleNamespace(config=SimpleNamespace(hip_residual=False), info={})) == []
    foot = departures(SimpleNamespace(config=SimpleNamespace(hip_residual=False), info={"loss_weights": {"foot": 1.0}}))
    assert len(foot) == 1 and "foot-sliding term" in foot[0] and "weight 1" in foot[0]
    assert departures(SimpleNamespace(config=SimpleNamespace(hip_residual=False), info={"loss_weights": {"foot": 0.0}})) == []
    latent = departures(SimpleNamespace(config=SimpleNamespace(hip_residual=False), info={"loss_weights": {"latent": 0.5}}))
    assert len(latent) == 1 and "latent term" in latent[0] and "weight 0.5" in latent[0]
    # L_style weighted by label, as a run's JSON gives it back (lists); weights of 1 are the paper's
    by_label = departures(SimpleNamespace(config=SimpleNamespace(hip_residual=False),
                                          info={"loss_weights": {"style_labels": [["active", 2.0], ["normal", 1.0]]}}))
    assert by_label == ["L_style is weighted 2 on the pairs whose style motion is active (the paper weighs every pair alike)"]
    assert departures(SimpleNamespace(config=SimpleNamespace(hip_residual=False), info={"loss_weights": {"style_labels": []}})) == []
    # a chain of runs (export records each run's weights): the stages of one weight merged, in order
    chain = [{"steps": 3000, "weights": {"style": 0.5, "cyc": 0.5}}] + [{"steps": 400, "weights": {"style": 100.0}}] * 4 + [
        {"steps": 400, "weights": {"style": 300.0}}] * 2
    staged = departures(SimpleNamespace(config=SimpleNamespace(hip_residual=False), info={
        "loss_weights": {"style": 300.0, "cyc": 0.5}, "loss_weights_by_stage": chain}))
    assert staged == ["the style loss term is weighted 0.5 for 3,000 steps, then 100 for 1,600 steps, then 300 for 800 "
                      "steps (the paper: 0.5)"]


def test_style_loss_weighted_by_pair_against_numpy(tiny):
    """L_style with per-pair weights: the mean over pairs of w · mean((g(μ_gen) − g(μ_target))²), the
    frozen encoder's μ (hip zeroed, as L_style has it) from the manifold's public ``encode`` and the Gram
    matrices in float64 numpy; weights of 1 give the paper's term."""
    from jaxcontact.transfer import style_loss

    model, clip = tiny
    x, _ = _norm(model, clip.features[:256].reshape(4, 64, 21, 12), clip.hip[:256].reshape(4, 64, 3))
    gen, target = x[:2], x[2:]
    m = model.manifold
    raw = np.asarray(x) * np.asarray(m.feature_std) + np.asarray(m.feature_mean)
    mu = [np.asarray(M.encode(m, raw[i].reshape(64, -1))[0], np.float64)
          for i in range(4)]
    g = [u.T @ u / u.shape[0] for u in mu]
    per_pair = np.array([np.mean((g[0] - g[2]) ** 2), np.mean((g[1] - g[3]) ** 2)])
    assert per_pair.min() > 1e-4 and abs(per_pair[0] - per_pair[1]) > 0.1 * per_pair.max()
    w = np.array([3.0, 0.5])
    got = float(style_loss(model, gen, target, pair_weights=jnp.asarray(w, jnp.float32)))
    assert abs(got - np.mean(w * per_pair)) < 1e-4 * np.mean(w * per_pair)
    plain = float(style_loss(model, gen, target))
    assert abs(plain - per_pair.mean()) < 1e-4 * per_pair.mean()
    assert abs(float(style_loss(model, gen, target, pair_weights=jnp.ones(2))) - plain) < 1e-6 * plain


@pytest.fixture(scope="module")
def evaluated_pair(tiny):
    """Two content and two style windows of the bundled walk, and the plain evaluation outputs of style
    transfer at 1.0 through the tiny generator: ``(model, classifier, content, style, outputs)``."""
    from jaxcontact import classifier as C
    from jaxcontact.evaluation.transfer import run_windows

    model, clip = tiny
    J = model.manifold.num_joints
    win = lambda s: {"features": np.stack([clip.features[a : a + 64] for a in s]).reshape(len(s), 64, J, 12),  # noqa: E731
                     "hip": np.stack([clip.hip[a : a + 64] for a in s]), "contacts": np.stack([clip.contacts[a : a + 64] for a in s])}
    content, style = win([0, 40]), win([100, 130])
    clf = C.load()
    return model, clf, content, style, run_windows(model, clf, content, style, (1.0, 0.0, 0.0), batch=2)


def test_evaluation_projects_each_output_along_its_own_hip(evaluated_pair):
    """``run_windows(project=True)`` (the evaluation's post-process probe) decodes the encoder's μ of each
    output along that output's own hip, worked out here from the unprojected outputs with the manifold's
    encoder and decoder; the hip and the content's reconstruction are left as they are."""
    from jaxcontact.evaluation.transfer import run_windows

    model, clf, content, style, plain = evaluated_pair
    m = model.manifold
    projected = run_windows(model, clf, content, style, (1.0, 0.0, 0.0), batch=2, project=True)
    for p, q in zip(plain, projected):
        x = np.asarray(p["features"]).reshape(64, -1)
        mu, _ = M.encode(m, x, p["hip"])
        want = np.asarray(M.decode(m, mu, p["hip"])).reshape(q["features"].shape)
        assert np.abs(want - x.reshape(want.shape)).max() > 1e-2  # projecting does move the output
        assert np.abs(q["features"] - want).max() < 1e-4 * max(1.0, np.abs(want).max())
        # the same generator output, from another compiled program (float32 rounding apart)
        np.testing.assert_allclose(q["hip"], p["hip"], rtol=0, atol=1e-5 * np.abs(p["hip"]).max())
        np.testing.assert_array_equal(q["real_positions"], p["real_positions"])


def test_evaluation_locks_the_feet_on_the_outputs_contacts(evaluated_pair):
    """``run_windows(lock="fdelta")`` and ``lock="self"``: each output's animation is the unlocked one with
    its toes held on f_δ(H) of the output's own hip, or on its unlocked animation's own contact labels
    (worked out here with f_δ and the footlock function), every foot height as it was; hip, features and the
    content's reconstruction are left as they are, and an unknown lock is refused."""
    from jaxcontact.fdelta import predict
    from jaxcontact.representation.footlock import RADIUS_CM, held_targets
    from jaxcontact.evaluation.transfer import run_windows

    model, clf, content, style, plain = evaluated_pair
    m = model.manifold
    par, off = m.skeleton.parents, np.asarray(m.skeleton.offsets)
    for source in ("fdelta", "self"):
        locked = run_windows(model, clf, content, style, (1.0, 0.0, 0.0), batch=2, lock=source)
        for p, q in zip(plain, locked):
            c = np.asarray(predict(model.fdelta, p["hip"])) if source == "fdelta" else p["contacts"]
            assert c.any()
            for leg, (ankle, toe) in enumerate(((m.feet()[0], m.feet()[1]), (m.feet()[2], m.feet()[3]))):
                knee, upper = par[ankle], par[par[ankle]]
                want = p["positions"][:, toe].copy()  # the toe held, at its own height
                want[:, [0, 2]] = np.asarray(held_targets(want[:, None, [0, 2]], c[:, leg], radius=RADIUS_CM))[:, 0]
                ankle_want = want - (p["positions"][:, toe] - p["positions"][:, ankle])  # the foot as animated
                reach = 0.99 * (np.linalg.norm(off[knee]) + np.linalg.norm(off[ankle]))
                ok = np.linalg.norm(ankle_want - q["positions"][:, upper], axis=-1) < reach  # a hold the leg reaches
                assert ok.mean() > 0.5 and np.abs(q["positions"][ok, toe] - want[ok]).max() < 0.01, source
                np.testing.assert_allclose(q["positions"][:, [ankle, toe], 1], p["positions"][:, [ankle, toe], 1], atol=1e-3)
            assert np.abs(q["positions"] - p["positions"]).max() > 0.1
            for k in ("hip", "features", "real_positions"):
                np.testing.assert_array_equal(q[k], p[k])
    with pytest.raises(ValueError, match="lock must be one of"):
        run_windows(model, clf, content, style, (1.0, 0.0, 0.0), batch=2, lock="feet")


def _phase_np(prob):
    """numpy's float64 twin of :func:`jaxcontact.transfer.gait_phase` for one ``(T, 2)`` window: a
    least-squares fit of c + a·cos ωτ + b·sin ωτ to left − right at each candidate ω (np.linalg.lstsq)."""
    s = np.asarray(prob, np.float64) @ np.array([1.0, -1.0])
    T = len(s)
    tau = np.arange(T) - (T - 1) / 2
    best = None
    for w in np.linspace(2 * np.pi / 128, 2 * np.pi / 12, 256):
        B = np.stack([np.ones(T), np.cos(w * tau), np.sin(w * tau)], 1)
        coef, *_ = np.linalg.lstsq(B, s, rcond=None)
        explained = s @ B @ coef
        if best is None or explained > best[0]:
            best = (explained, w, coef)
    _, w, (c, a, b) = best
    return w * tau - np.arctan2(b, a), np.hypot(a, b)


def _walk_contacts(T, period, offset, stance=0.6):
    """Left and right contacts of an even walk: each foot down for ``stance`` of a ``period``-frame cycle, the
    left foot landing at ``offset`` (and every period after), the right half a cycle later."""
    t = np.arange(T)
    left = ((t - offset) % period) < stance * period
    right = ((t - offset - period / 2) % period) < stance * period
    return np.stack([left, right], -1).astype(np.float32)


def test_gait_phase_against_a_walk_worked_out_by_hand_and_numpy():
    """An even walk's phase is 2π(t − t₀)/P with t₀ the middle of the left foot's single support (left foot
    down at ``offset``, the right foot lifting 0.1 P later, the right landing at 0.5 P): 0.3 P after the left
    lands. The steady cycle fitted to the window gives it to within 0.15 rad (under a frame)."""
    from jaxcontact.transfer import gait_phase

    for period, offset in ((34.0, 5.0), (44.0, 20.0), (24.0, 3.0), (56.0, 30.0)):
        c = _walk_contacts(64, period, offset)
        phase, amp = (np.asarray(v, np.float64) for v in gait_phase(c))
        want = 2 * np.pi * (np.arange(64) - offset - 0.3 * period) / period
        err = np.angle(np.exp(1j * (phase - want)))  # the difference, wrapped to (−π, π]
        assert np.abs(err).max() < 0.15, (period, np.abs(err).max())
        assert 1.1 < float(amp) < 1.3  # the square-ish wave's fundamental, 4/π·sin(0.4π)·... ≈ 1.2; no gait gives 0
        assert np.all(np.diff(phase) > 0)
    # a batch of realistic probabilities against numpy in float64
    rng = np.random.default_rng(3)
    prob = np.clip(np.stack([_walk_contacts(64, 30 + 8 * b, 3 * b) for b in range(3)]) + rng.uniform(-0.2, 0.2, (3, 64, 2)), 0, 1)
    got, amp = gait_phase(prob.astype(np.float32))
    for b in range(3):
        want, want_amp = _phase_np(prob[b])
        assert np.abs(np.asarray(got[b]) - want).max() < 1e-3 and abs(float(amp[b]) - want_amp) < 1e-4
    _, still = gait_phase(np.ones((64, 2), np.float32))  # both feet down throughout: no alternation
    assert float(still) < 1e-3


def test_retime_against_numpy():
    """A signal of phase 2πt/P re-timed to the phase 2πt/P + δ(t) is the signal at t + δ(t)·P/2π, read by
    linear interpolation; targets past the phase's range are first moved by whole cycles (the signal is
    periodic here, so this is exact)."""
    from jaxcontact.transfer import retime

    T, P = 64, 32.0
    t = np.arange(T, dtype=np.float64)
    sig = np.stack([np.sin(2 * np.pi * t / P), np.cos(4 * np.pi * t / P) + 0.3], 1)
    delta = 1.2 * np.sin(t / 9.0)  # up to ±6 frames, past both ends
    got = np.asarray(retime(sig.astype(np.float32), (2 * np.pi * t / P).astype(np.float32), (2 * np.pi * t / P + delta).astype(np.float32)))
    tq = t + delta * P / (2 * np.pi)
    tq = np.where(tq > T - 1, tq - P, np.where(tq < 0, tq + P, tq))
    want = np.stack([np.interp(tq, t, sig[:, c]) for c in range(2)], 1)
    assert np.abs(got - want).max() < 1e-4
    # re-timed to its own phase, a signal is itself
    np.testing.assert_allclose(np.asarray(retime(sig.astype(np.float32), (2 * np.pi * t / P).astype(np.float32),
                                                 (2 * np.pi * t / P).astype(np.float32))), sig, atol=1e-5)


def test_timing_dial_registers_the_gaits_before_it_blends_them(tiny):
    """The ``"timing"`` contact dial (a departure, the bundled file's): the ``"gait"`` rule H₀ + w·(fast(h_k) −
    fast(H₀)) at weights 0 and 1, with the latent H₀'s; in between, H₀'s gait and the contact motion's both
    re-timed to (1 − w)·φ₀ + w·φ_k and blended, worked out with numpy from f_δ's contacts of the two hips. A
    contact motion that stands still takes the gait rule. Every case runs in one program, mapped by jax.vmap
    over weights and contact motions."""
    from jaxcontact.fdelta import model as fdm
    from jaxcontact.transfer import retime
    from jaxcontact.transfer.api import TIMING_MIN_AMPLITUDE

    model, clip = tiny
    # a correction head starts near the content's own hip, so H₀ walks as the content does
    model = dataclasses.replace(model, config=dataclasses.replace(model.config, hip_residual=True))
    timing = model.with_dials(contact="timing")
    a = (clip.features[:64], clip.hip[:64])
    k = (clip.features[150:214], clip.hip[150:214])
    run = jax.jit(jax.vmap(lambda m, w, kh: transfer(m, a, k, (k[0], kh), style_weight=0.6, contact_weight=w),
                           in_axes=(None, 0, 0)))
    ws = np.array([0.0, 1.0, 0.3, 0.7, 0.5], np.float32)
    khs = np.stack([k[1]] * 4 + [np.zeros_like(k[1])])  # the last: a contact motion standing still
    out_t = run(timing, ws, khs)
    H0 = np.asarray(out_t.hip[0], np.float64)  # weight 0: the output of the content's codes
    fast = lambda h: np.asarray(h, np.float64) - _moving_average(h, 31)  # noqa: E731
    gait = lambda i: H0 + float(ws[i]) * (fast(khs[i]) - fast(H0))  # noqa: E731  the gait rule, in numpy
    for i in range(5):  # the latent is z₀ at every weight
        np.testing.assert_allclose(out_t.z[i], out_t.z[0], atol=1e-6)
    for i in (1, 4):  # weight 1, and no gait to re-time at 0.5: the gait rule
        assert np.abs(np.asarray(out_t.hip[i]) - gait(i)).max() < 1e-4 * np.abs(gait(i)).max(), i
    prob = lambda h: np.asarray(fdm.probability(model.fdelta, jnp.asarray(h, jnp.float32)), np.float64)  # noqa: E731
    (p0, a0), (pk, ak) = _phase_np(prob(H0)), _phase_np(prob(k[1]))
    assert min(a0, ak) > TIMING_MIN_AMPLITUDE and min(p0[-1] - p0[0], pk[-1] - pk[0]) >= 2 * np.pi  # it re-times
    pk = pk - 2 * np.pi * np.round((pk - p0).mean() / (2 * np.pi))
    f32 = lambda x: np.asarray(x, np.float32)  # noqa: E731
    for i in (2, 3):
        w = float(ws[i])
        target = (1 - w) * p0 + w * pk
        blend = (1 - w) * np.asarray(retime(f32(fast(H0)), f32(p0), f32(target))) + w * np.asarray(retime(f32(fast(k[1])), f32(pk), f32(target)))
        want = H0 + blend - fast(H0)
        got = np.asarray(out_t.hip[i])
        assert np.abs(got - want).max() < 2e-3 * np.abs(want).max(), w
        assert np.abs(got - gait(i)).max() > 5e-2 * np.abs(want).max()  # not the gait rule
    g = jax.jit(jax.grad(lambda w: jnp.sum(transfer(timing, a, k, k, contact_weight=w).features[..., 0:3] ** 2)))(0.5)
    assert np.isfinite(float(g)) and float(g) != 0.0


def test_transfer_refuses_windows_that_do_not_fit_naming_the_motion(tiny):
    """One window of each motion, of one length, each on the model's skeleton; anything else is refused with
    the motion named, before anything is computed (under jax.jit too: shapes are static), and so is a
    concrete weight outside [0, 1]."""
    model, clip = tiny
    a, b = (clip.features[:64], clip.hip[:64]), (clip.features[100:164], clip.hip[100:164])
    short = (clip.features[:40], clip.hip[:40])
    cases = [
        ((a, short), {}, r"the style window has 40 frames, the content window 64: transfer takes windows of one length"),
        ((a, b, short), {}, "the contact window has 40 frames"),
        ((a, b, b, short), {}, "the trajectory window has 40 frames"),
        (((a[0][:, :10], a[1]), b), {}, r"the content window's features must be \(T, 21, 12\) for this model, got \(64, 10, 12\)"),
        ((a, (b[0], b[1][:, :2])), {}, r"the style window's hip must be \(64, 3\), got \(64, 2\)"),
        (((a[0][:50], a[1][:50]), b), {}, r"windows must have a multiple of 8 frames, got 50 \(content\)"),
    ]
    for args, kw, says in cases:
        for fn in (transfer, jax.jit(transfer)):
            with pytest.raises(ValueError, match=says):
                fn(model, *args, **kw)
    with pytest.raises(ValueError, match=r"contact_weight must be in \[0, 1\], got 1.5"):  # a concrete weight;
        transfer(model, a, b, contact_weight=1.5)  # a traced one (under jax.jit) is not checked


def test_content_detail_adds_what_the_manifold_leaves_out_of_the_content(tiny):
    """``content_detail = d`` (a departure): the output is the paper's D(z, H) plus d·(1 − w_ct) times the content
    less its projection, the projection taken through the manifold's own public ``project`` on raw features (cm),
    not through the generator's code; 0 leaves the paper's output bit for bit, and values outside [0, 1] are
    refused."""
    model, clip = tiny
    a = (clip.features[:64], clip.hip[:64])
    s = (clip.features[120:184], clip.hip[120:184])
    m = model.manifold
    flat = np.asarray(clip.features[:64], np.float64).reshape(64, -1)
    leftover = (flat - np.asarray(M.model.project(m, clip.features[:64].reshape(64, -1), clip.hip[:64]), np.float64))
    leftover = leftover.reshape(64, m.num_joints, 12)
    assert np.abs(leftover).max() > 1.0  # the manifold leaves out centimetres of the real walk
    run = jax.jit(lambda mm, wc: transfer(mm, a, s, style_weight=0.7, contact_weight=wc))
    paper = run(model, 0.0)
    for d, wc in ((0.5, 0.0), (0.5, 0.4), (0.5, 1.0)):  # one rule set (one program): d·(1 − w_ct) with w_ct traced
        out = run(model.with_rules(model.rules.replace(content_detail=d)), wc)
        want_z = run(model, wc).z
        np.testing.assert_allclose(out.z, want_z, atol=1e-5)  # the generator's codes are untouched (float32 rounding)
        want = np.asarray(run(model, wc).features, np.float64) + d * (1 - wc) * leftover
        err = np.abs(np.asarray(out.features, np.float64) - want).max()
        assert err < 2e-4 * np.abs(leftover).max(), (d, wc, err)  # float32 rounding: 3.5e-5 cm of 13 cm left out
    np.testing.assert_array_equal(run(model.with_rules(model.rules.replace(content_detail=0.0)), 0.0).features, paper.features)
    # the legs' share: its 31-frame centred moving average (ends mirrored: frame -k is frame k), or none of it
    legs = np.array([n.startswith(("UpperLeg", "LowerLeg", "Foot", "Toes")) for n in m.skeleton.names])
    assert legs.sum() == 8
    padded = np.concatenate([leftover[1:16][::-1], leftover, leftover[-16:-1][::-1]])
    slow = np.stack([padded[t : t + 31].mean(axis=0) for t in range(64)])
    assert np.abs(slow - leftover)[:, legs].max() > 0.2 * np.abs(leftover[:, legs]).max()  # a fast part to leave out
    for share, on_legs in (("slow", slow), ("none", np.zeros_like(leftover))):
        out = run(model.with_rules(model.rules.replace(content_detail=0.5, detail_legs=share)), 0.0)
        want = np.asarray(paper.features, np.float64) + 0.5 * np.where(legs[:, None], on_legs, leftover)
        err = np.abs(np.asarray(out.features, np.float64) - want).max()
        assert err < 2e-4 * np.abs(leftover).max(), (share, err)
    with pytest.raises(ValueError, match="detail_legs must be one of"):
        model.rules.replace(detail_legs="fast")
    assert "content detail 1, legs slow" in model.rules.replace(content_detail=1.0, detail_legs="slow").describe()
    for bad in (-0.1, 1.5, float("nan"), True):
        with pytest.raises(ValueError, match="content_detail must be in"):
            model.rules.replace(content_detail=bad)
    assert "content detail 0.5" in model.rules.replace(content_detail=0.5).describe()


def test_walks_needs_alternating_steps_and_travel():
    """``hip_parts.walks``: an even walk's contacts with the root travelling 40 cm/s walk; the same steps in place
    (a shuffle, 10 cm/s), both feet down (a stand, at walking speed) and a walk of under one cycle do not; the
    speed is the mean ground velocity's length (hand-worked: 1.2 cm a frame forward and 0.9 sideways is 45 cm/s)."""
    from jaxcontact.transfer.hip_parts import WALK_MIN_SPEED, walks

    assert WALK_MIN_SPEED == 25.0
    hip = lambda vx, vz: np.tile(np.array([[vx, vz, 0.0]], np.float32), (64, 1))  # noqa: E731
    steps = _walk_contacts(64, 32.0, 4.0)
    cases = [(steps, hip(0.9, 1.2), True), (steps, hip(0.0, 40 / 30), True), (steps, hip(0.0, 10 / 30), False),
             (np.ones((64, 2), np.float32), hip(0.0, 40 / 30), False), (_walk_contacts(64, 100.0, 4.0), hip(0.0, 1.5), False),
             (steps, hip(0.0, 24.9 / 30), False), (steps, hip(0.0, 25.1 / 30), True)]
    got = np.asarray(walks(np.stack([c[0] for c in cases]), np.stack([c[1] for c in cases])))
    assert got.tolist() == [c[2] for c in cases]


def test_walking_limbs_keep_a_still_contents_limbs_and_its_spines_motion(tiny):
    """``style_limbs = "walking"`` (a departure): in a window where the content stands (its hip still), the output's
    arm and leg joints are the content's features exactly and its spine's are the content's plus the window's mean
    difference of the paper's output from the content (worked out with numpy from the paper's output); on a walking
    window it is the paper's output; a bad value is refused."""
    from jaxcontact.transfer.api import limb_joints

    model, clip = tiny
    walking = (clip.features[:64], clip.hip[:64])
    still = (clip.features[:64], np.zeros((64, 3), np.float32))
    s = (clip.features[120:184], clip.hip[120:184])
    limbs = limb_joints(model)
    names = model.manifold.skeleton.names
    assert limbs[names.index("Hand_L")] and limbs[names.index("Toes_R")] and not limbs[names.index("Head")]
    assert not limbs[0] and 12 < limbs.sum() < len(names)  # the hips and the spine are not limbs
    rules = model.rules.replace(style_limbs="walking")
    run = jax.jit(lambda mm, c: transfer(mm, c, s, style_weight=1.0))
    paper, kept = run(model, still), run(model.with_rules(rules), still)
    c = np.asarray(still[0], np.float64)
    y = np.asarray(paper.features, np.float64)
    want = np.where(limbs[:, None], c, c + (y - c).mean(axis=0))
    assert np.abs(np.asarray(kept.features, np.float64) - want).max() < 1e-3
    assert np.abs(np.asarray(kept.features)[:, limbs] - c[:, limbs]).max() < 1e-3  # to float32 rounding of cm
    assert np.abs(y[:, limbs] - c[:, limbs]).max() > 1.0  # the paper's output moved the limbs
    tree_allclose(run(model.with_rules(rules), walking), run(model, walking), atol=1e-4, rtol=1e-5)
    with pytest.raises(ValueError, match="style_limbs must be one of"):
        model.rules.replace(style_limbs="sometimes")
