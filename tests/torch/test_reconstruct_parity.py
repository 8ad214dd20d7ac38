"""The torch twin of the reconstruction (features and hip → local rotations, root and joint positions):
against the independent BVH reader's FK on a bundled walk, and against
:func:`jaxcontact.representation.reconstruct.decode` in every mode, with and without the drift gain."""

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="PyTorch is not installed (pip install -e '.[torch]')")

from helpers import CLIPS, reference_30fps_cm  # noqa: E402

import jaxcontact as jc  # noqa: E402
from jaxcontact.representation.clip import encode_motion  # noqa: E402
from jaxcontact.torch import animation_module  # noqa: E402
from jaxcontact.torch.reconstruct import Animation, decode  # noqa: E402

WALK = CLIPS / "dataset-2_walk_normal_001.bvh.gz"


def test_torch_reconstruction_of_a_walk_matches_the_independent_reader():
    """A bundled Bandai walk's own features, decoded in torch (float64) from its first frame's root position
    and heading, put every joint of every frame within 2e-3 cm of the positions FK of the file's text gives
    (its features were encoded in float32; the JAX decode's bar is the same), by rotation and by velocity."""
    names, ref = reference_30fps_cm(WALK)
    clip = encode_motion(jc.load_bvh(WALK))
    enc, skel = clip.encoded, clip.motion.skeleton
    cols = [names.index(n) for n in skel.names]
    f, h, p0, yaw0 = (torch.from_numpy(np.asarray(a, np.float64)) for a in (enc.features, enc.hip, enc.root_pos[0],
                                                                              enc.root_yaw[0]))
    for mode in ("rotation", "velocity"):
        _, _, gp = decode(f, h, np.asarray(skel.offsets), p0, yaw0, parents=skel.parents,
                          main_child=clip.main_children(), rules=jc.InferenceRules(mode=mode))
        got = gp.numpy() + np.array([0.0, float(enc.floor), 0.0])  # the floor the encoding took out
        err = np.linalg.norm(got - ref[:, cols], axis=-1)
        assert got.shape == ref[:, cols].shape and err.max() < 2e-3, (mode, err.max())


def test_torch_reconstruction_matches_jax_in_every_mode(x64):
    """Two windows of a walk, each from its own start position and heading: local rotations, root and joint
    positions agree with the JAX decode to 1e-10 of their scale in float64 (rotation, position, velocity by
    the paper's prefix sum and with the bundled manifold's drift gain) and to 1e-5 in float32; the manifold's
    own gain is :func:`animation_module`'s default; gradients reach the features; bad input is refused."""
    import jax.numpy as jnp

    from jaxcontact.representation.reconstruct import decode as jdecode

    m = jc.load_manifold()
    assert m.rules.drift_gain > 0
    clip = encode_motion(jc.load_bvh(WALK), m.profile)
    J = m.num_joints
    f = np.stack([clip.features[0:64], clip.features[60:124]]).reshape(2, 64, J, 12)
    h = np.stack([clip.hip[0:64], clip.hip[60:124]])
    sp, sy = np.array([[10.0, 0.0, -5.0], [-40.0, 0.0, 30.0]]), np.array([0.3, -2.0])
    skel, mc = m.skeleton, m.main_children()
    rel = lambda a, b: np.abs(np.asarray(a, np.float64) - b).max() / max(1.0, np.abs(b).max())  # noqa: E731
    for mode, k, dtype in (("rotation", 0.0, np.float64), ("position", 0.0, np.float64), ("velocity", 0.0, np.float64),
                           ("velocity", None, np.float64), ("velocity", None, np.float32)):
        gain = m.rules.drift_gain if k is None else k
        rules = jc.InferenceRules(mode=mode, drift_gain=gain)
        ins = [np.asarray(a, dtype) for a in (f, h, sp, sy)]
        want = [np.asarray(a) for a in jdecode(*(jnp.asarray(a) for a in ins[:2]), skel.offsets,
                                               *(jnp.asarray(a) for a in ins[2:]), parents=skel.parents, main_child=mc,
                                               rules=rules)]
        module = animation_module(m, None if k is None else rules, torch.float32 if dtype == np.float32 else torch.float64)
        assert module.rules == rules
        got = module(*(torch.from_numpy(a) for a in ins))
        tol = 1e-5 if dtype == np.float32 else 1e-10
        for name, g, w in zip(("local rotations", "root", "positions"), got, want):
            assert g.dtype == torch.from_numpy(ins[0]).dtype and g.shape == w.shape and rel(g.numpy(), w) < tol, (
                mode, gain, dtype.__name__, name, rel(g.numpy(), w))
    x = torch.from_numpy(f.astype(np.float64)).requires_grad_(True)
    _, _, gp = animation_module(m, dtype=torch.float64)(x, torch.from_numpy(h.astype(np.float64)))
    gp[..., 0].sum().backward()
    assert torch.isfinite(x.grad).all() and x.grad.abs().max() > 0
    with pytest.raises(TypeError, match="rules must be an InferenceRules, got str"):
        Animation(skel.offsets, skel.parents, mc, "positions")
    with pytest.raises(ValueError, match=r"drift_gain must be in \[0, 1\]"):
        animation_module(m, m.rules.replace(drift_gain=1.5))
    with pytest.raises(ValueError, match=rf"features must be \(\.\.\., T, {J}, 12\) and hip"):
        module(torch.zeros(2, 64, J, 6), torch.zeros(2, 64, 3))
