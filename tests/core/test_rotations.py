"""Rotation math against scipy in float64 (the oracle), plus corner cases and gradients."""

import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from jaxcontact import rotations as rot

pytestmark = pytest.mark.usefixtures("x64")
TOL = 1e-10


def random_quats(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def near_pi_quats(rng, n):
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = np.pi - 10.0 ** rng.uniform(-12, -2, size=n)
    angle[: n // 4] = np.pi
    return np.concatenate([np.cos(angle / 2)[:, None], axis * np.sin(angle / 2)[:, None]], axis=-1)


def sp(q):
    return Rotation.from_quat(np.array(q), scalar_first=True)


def assert_same_rotation(q1, q2, tol=TOL):
    q1, q2 = np.asarray(q1), np.asarray(q2)
    d = np.minimum(np.abs(q1 - q2).max(-1), np.abs(q1 + q2).max(-1))
    assert d.max() < tol, d.max()


def euler_cases(rng, n=500):
    e = rng.uniform(-np.pi, np.pi, size=(n, 3))
    e[:, 1] = rng.uniform(-np.pi / 2, np.pi / 2, size=n)
    e[:20, 1] = np.pi / 2  # gimbal lock
    e[20:40, 1] = -np.pi / 2
    e[40:60, 1] = np.pi / 2 - 10.0 ** rng.uniform(-9, -4, size=20)  # near gimbal lock
    e[60:80, 1] = -np.pi / 2 + 10.0 ** rng.uniform(-9, -4, size=20)
    e[80:100] = np.pi - 1e-9  # near π on every axis
    return e


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_from_euler_matches_scipy(order):
    e = euler_cases(np.random.default_rng(1))
    q = rot.from_euler(e, order)
    assert q.dtype == jnp.float64
    assert_same_rotation(q, Rotation.from_euler(order, e).as_quat(scalar_first=True))
    np.testing.assert_allclose(rot.to_matrix(q), Rotation.from_euler(order, e).as_matrix(), atol=TOL)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_to_euler_matches_scipy(order):
    rng = np.random.default_rng(2)
    q = np.concatenate([random_quats(rng, 300), near_pi_quats(rng, 100),
                        Rotation.from_euler(order, euler_cases(rng)).as_quat(scalar_first=True)])
    e = np.array(rot.to_euler(q, order))
    # the angles reproduce the rotation (always, gimbal lock included) ...
    np.testing.assert_allclose(Rotation.from_euler(order, e).as_matrix(), sp(q).as_matrix(), atol=TOL)
    # ... and equal scipy's angles, which use the same conventions at gimbal lock (third angle = 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        ref = sp(q).as_euler(order)
    diff = np.angle(np.exp(1j * (e - ref)))
    # scipy declares gimbal lock within 1e-7 of it; we resolve the angles down to 1e-12
    unlocked = np.abs(np.abs(ref[:, 1]) - np.pi / 2) > 2e-7
    assert np.abs(diff[unlocked]).max() < 1e-9
    exact_lock = np.abs(np.abs(ref[:, 1]) - np.pi / 2) < 1e-15
    assert exact_lock.sum() >= 40 and np.abs(diff[exact_lock]).max() < 1e-9
    assert np.all(np.abs(e[:, 1]) <= np.pi / 2 + 1e-12)


def test_euler_is_intrinsic_in_order():
    # order "ZXY" means R = Rz(a) Rx(b) Ry(c), written out by hand
    a, b, c = 0.3, -0.7, 1.1
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    Ry = np.array([[np.cos(c), 0, np.sin(c)], [0, 1, 0], [-np.sin(c), 0, np.cos(c)]])
    np.testing.assert_allclose(rot.to_matrix(rot.from_euler(jnp.array([a, b, c]), "ZXY")), Rz @ Rx @ Ry, atol=TOL)


def test_matrix_conversions_match_scipy():
    rng = np.random.default_rng(3)
    q = np.concatenate([random_quats(rng, 500), near_pi_quats(rng, 200), [[1, 0, 0, 0], [0, 1, 0, 0]]])
    m = sp(q).as_matrix()
    np.testing.assert_allclose(rot.to_matrix(q), m, atol=TOL)
    q2 = rot.from_matrix(m)
    assert_same_rotation(q2, q)
    np.testing.assert_allclose(jnp.linalg.norm(q2, axis=-1), 1, atol=TOL)


def test_product_is_matrix_product_and_composition():
    rng = np.random.default_rng(4)
    a, b = random_quats(rng, 200), random_quats(rng, 200)
    ab = rot.mul(a, b)
    np.testing.assert_allclose(rot.to_matrix(ab), sp(a).as_matrix() @ sp(b).as_matrix(), atol=TOL)
    assert_same_rotation(ab, (sp(a) * sp(b)).as_quat(scalar_first=True))
    # b is applied first
    v = rng.normal(size=(200, 3))
    np.testing.assert_allclose(rot.rotate(ab, v), rot.rotate(a, rot.rotate(b, v)), atol=TOL)


def test_rotate_inverse_conjugate():
    rng = np.random.default_rng(5)
    q, v = random_quats(rng, 300), rng.normal(size=(300, 3))
    np.testing.assert_allclose(rot.rotate(q, v), sp(q).apply(v), atol=TOL)
    np.testing.assert_allclose(rot.inv_rotate(q, v), sp(q).inv().apply(v), atol=TOL)
    assert_same_rotation(rot.inv(q), sp(q).inv().as_quat(scalar_first=True))
    np.testing.assert_allclose(rot.conj(q), q * np.array([1, -1, -1, -1]), atol=0)
    # inverse of a non-unit quaternion
    np.testing.assert_allclose(rot.mul(2 * q, rot.inv(2 * q)), np.tile([1.0, 0, 0, 0], (300, 1)), atol=TOL)
    assert_same_rotation(rot.inv_mul(q, q), np.tile([1.0, 0, 0, 0], (300, 1)))


def test_normalize():
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(rot.normalize(v), [[0.6, 0.8, 0.0], [0, 0, 0]], atol=TOL)


def test_broadcasting():
    rng = np.random.default_rng(6)
    a = random_quats(rng, 15).reshape(3, 5, 4)
    b = random_quats(rng, 21).reshape(7, 3, 1, 4)
    out = rot.mul(a, b)
    assert out.shape == (7, 3, 5, 4)
    ref = (sp(np.broadcast_to(a, (7, 3, 5, 4)).reshape(-1, 4)) * sp(np.broadcast_to(b, (7, 3, 5, 4)).reshape(-1, 4)))
    assert_same_rotation(out.reshape(-1, 4), ref.as_quat(scalar_first=True))
    assert rot.rotate(a, rng.normal(size=(7, 3, 1, 3))).shape == (7, 3, 5, 3)
    assert rot.slerp(a, b, 0.5).shape == (7, 3, 5, 4)


def test_log_exp_match_scipy():
    rng = np.random.default_rng(7)
    q = np.concatenate([random_quats(rng, 300), near_pi_quats(rng, 100)])
    small = Rotation.from_rotvec(rng.normal(size=(50, 3)) * 1e-9).as_quat(scalar_first=True)
    q = np.concatenate([q, small, [[1.0, 0, 0, 0]]])
    rv = np.array(rot.log(q))
    ref = sp(q).as_rotvec()
    # at exactly π the axis sign is arbitrary; compare rotations there, vectors elsewhere
    np.testing.assert_allclose(Rotation.from_rotvec(rv).as_matrix(), sp(q).as_matrix(), atol=TOL)
    away = np.linalg.norm(ref, axis=-1) < np.pi - 1e-6
    np.testing.assert_allclose(rv[away], ref[away], atol=TOL)
    assert np.all(np.linalg.norm(rv, axis=-1) <= np.pi + 1e-12)
    v = np.concatenate([rng.normal(size=(300, 3)), rng.normal(size=(20, 3)) * 1e-8, np.zeros((1, 3))])
    assert_same_rotation(rot.exp(v), Rotation.from_rotvec(v).as_quat(scalar_first=True))


def test_slerp_matches_scipy():
    rng = np.random.default_rng(8)
    for _ in range(20):
        q01 = random_quats(rng, 2)
        ts = rng.uniform(0, 1, size=9)
        ref = Slerp([0, 1], sp(q01))(ts).as_quat(scalar_first=True)
        assert_same_rotation(rot.slerp(q01[0], q01[1], ts), ref)
    # endpoints, and identical inputs
    q = random_quats(rng, 1)[0]
    assert_same_rotation(rot.slerp(q, q, 0.3), q)
    assert_same_rotation(rot.slerp(q, -q, 0.3), q)


def test_between():
    rng = np.random.default_rng(9)
    u, v = rng.normal(size=(300, 3)), rng.normal(size=(300, 3))
    u[:10] = -v[:10] * 2.0  # antiparallel
    u[10:20] = v[10:20] * 3.0  # parallel
    q = rot.between(u, v)
    un = u / np.linalg.norm(u, axis=-1, keepdims=True)
    vn = v / np.linalg.norm(v, axis=-1, keepdims=True)
    np.testing.assert_allclose(rot.rotate(q, un), vn, atol=1e-9)
    # the shortest rotation: its angle is the angle between the vectors
    angle = np.linalg.norm(sp(q).as_rotvec(), axis=-1)
    np.testing.assert_allclose(angle, np.arccos(np.clip(np.sum(un * vn, -1), -1, 1)), atol=1e-7)
    # zero vectors give the identity
    np.testing.assert_allclose(rot.between(np.zeros(3), np.ones(3)), [1, 0, 0, 0], atol=0)


def test_2axis_columns_and_back():
    rng = np.random.default_rng(10)
    q = np.concatenate([random_quats(rng, 300), near_pi_quats(rng, 100)])
    m = sp(q).as_matrix()
    f = np.asarray(rot.to_2axis(q))
    np.testing.assert_allclose(f[:, :3], m[:, :, 2], atol=TOL)  # z column (forward)
    np.testing.assert_allclose(f[:, 3:], m[:, :, 1], atol=TOL)  # y column (up)
    assert_same_rotation(rot.from_2axis(f), q)
    np.testing.assert_allclose(rot.from_2axis_matrix(f), m, atol=TOL)
    # a perturbed, unnormalised input still decodes to a proper rotation keeping the forward axis
    g = f * 3.0 + rng.normal(size=f.shape) * 0.05
    r = np.asarray(rot.from_2axis_matrix(g))
    np.testing.assert_allclose(np.swapaxes(r, -1, -2) @ r, np.broadcast_to(np.eye(3), r.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(r), 1, atol=1e-9)
    np.testing.assert_allclose(r[:, :, 2], g[:, :3] / np.linalg.norm(g[:, :3], axis=-1, keepdims=True), atol=1e-12)


def test_unroll_hemisphere():
    rng = np.random.default_rng(11)
    q = random_quats(rng, 50 * 3).reshape(50, 3, 4)
    signs = rng.choice([-1.0, 1.0], size=(50, 3, 1))
    u = np.asarray(rot.unroll(q * signs, axis=0))
    assert np.all(np.sum(u[1:] * u[:-1], axis=-1) >= 0)
    assert_same_rotation(u.reshape(-1, 4), q.reshape(-1, 4))
    np.testing.assert_allclose(u[0], (q * signs)[0])


def test_yaw_roundtrip():
    th = np.linspace(-3.1, 3.1, 21)
    np.testing.assert_allclose(rot.yaw(rot.from_yaw(th)), th, atol=TOL)
    np.testing.assert_allclose(rot.to_matrix(rot.from_yaw(th)), Rotation.from_euler("Y", th[:, None]).as_matrix(), atol=TOL)


def test_float32_is_kept():
    with jax.enable_x64(False):
        q = jnp.asarray(random_quats(np.random.default_rng(0), 4), dtype=jnp.float32)
        for out in (rot.mul(q, q), rot.to_euler(q, "ZXY"), rot.log(q), rot.to_2axis(q), rot.from_matrix(rot.to_matrix(q))):
            assert out.dtype == jnp.float32


IDENTITY = jnp.array([1.0, 0.0, 0.0, 0.0])
ZERO3 = jnp.zeros(3)
ZERO6 = jnp.zeros(6)

GRAD_CASES = {
    "normalize(0)": (lambda v: jnp.sum(rot.normalize(v)), ZERO3),
    "safe_norm(0)": (lambda v: rot.safe_norm(v), ZERO3),
    "exp(0)": (lambda v: jnp.sum(rot.exp(v)), ZERO3),
    "log(identity)": (lambda q: jnp.sum(rot.log(q)), IDENTITY),
    "to_euler(identity)": (lambda q: jnp.sum(rot.to_euler(q, "ZXY")), IDENTITY),
    "from_euler(0)": (lambda e: jnp.sum(rot.from_euler(e, "YXZ")), ZERO3),
    "from_matrix(I)": (lambda m: jnp.sum(rot.from_matrix(m)), jnp.eye(3)),
    "to_matrix(identity)": (lambda q: jnp.sum(rot.to_matrix(q)), IDENTITY),
    "between(0, 0)": (lambda v: jnp.sum(rot.between(v, v)), ZERO3),
    "between(u, u)": (lambda v: jnp.sum(rot.between(v, jnp.array([0.0, 0, 1]))), jnp.array([0.0, 0, 1])),
    "from_2axis(0)": (lambda f: jnp.sum(rot.from_2axis(f)), ZERO6),
    "from_2axis(identity)": (lambda f: jnp.sum(rot.from_2axis(f)), jnp.array([0.0, 0, 1, 0, 1, 0])),
    "slerp(identity, identity)": (lambda q: jnp.sum(rot.slerp(q, q, 0.5)), IDENTITY),
    "rotate(identity, 0)": (lambda q: jnp.sum(rot.rotate(q, ZERO3)), IDENTITY),
    "inv(0)": (lambda q: jnp.sum(rot.inv(q)), jnp.zeros(4)),
    "yaw(identity)": (lambda q: rot.yaw(q), IDENTITY),
}


@pytest.mark.parametrize("dtype", [jnp.float64, jnp.float32])
def test_gradients_finite(dtype):
    """Every case's gradient at its singular point, all of them in one compiled program per dtype."""
    grads = jax.jit(lambda xs: {k: jax.grad(fn)(xs[k]) for k, (fn, _) in GRAD_CASES.items()})(
        {k: x.astype(dtype) for k, (_, x) in GRAD_CASES.items()})
    bad = {k: np.asarray(g) for k, g in grads.items() if not np.all(np.isfinite(np.asarray(g)))}
    assert not bad, bad
    assert all(g.dtype == dtype for g in grads.values())


def test_gradient_matches_finite_differences():
    # d/de of the rotated vector, through from_euler, against central differences
    v = np.array([0.3, -0.2, 0.9])
    f = lambda e: rot.rotate(rot.from_euler(e, "ZXY"), v)  # noqa: E731
    e0 = np.array([0.4, -0.3, 1.2])
    J = np.asarray(jax.jacfwd(f)(jnp.asarray(e0)))
    h = 1e-6
    fd = np.stack([(np.asarray(f(e0 + h * np.eye(3)[k])) - np.asarray(f(e0 - h * np.eye(3)[k]))) / (2 * h) for k in range(3)], -1)
    np.testing.assert_allclose(J, fd, atol=1e-8)


def test_bad_order():
    with pytest.raises(ValueError, match="Euler order"):
        rot.from_euler(jnp.zeros(3), "XXY")
