"""Quaternion and rotation math in ``jax.numpy``.

Glossary (the one convention of the project; see also docs/api.md, "Conventions in brief"):

* **Quaternion** ``q``: an array of shape ``(..., 4)`` ordered ``(w, x, y, z)``, w first.
  Unit quaternions represent rotations; ``q`` and ``-q`` are the same rotation.
* **Product** ``mul(a, b)``: the Hamilton product. As a rotation it applies ``b`` first and then ``a``
  (column-vector convention), so a joint's global rotation is ``mul(parent_global, local)``.
* **Rotation matrix** ``R``: shape ``(..., 3, 3)``, an *active* rotation of column vectors, ``v' = R @ v``.
  ``to_matrix(mul(a, b)) == to_matrix(a) @ to_matrix(b)``.
* **Euler angles** ``e``: shape ``(..., 3)``, radians, **intrinsic** in the given order: order ``"ZXY"``
  means ``R = Rz(e[0]) @ Rx(e[1]) @ Ry(e[2])``. (scipy spells this ``Rotation.from_euler("ZXY", e)``
  with upper-case letters.) BVH files store degrees; the BVH reader converts once at load time.
* **Rotation vector / axis-angle** (``log``/``exp``): shape ``(..., 3)``, the unit axis times the angle
  in radians, with the angle in ``[0, π]``.
* **2-axis form** (``to_2axis``/``from_2axis``): shape ``(..., 6)``, the **z column (forward) followed by
  the y column (up)** of the rotation matrix. This is columns, not pytorch3d's "6D" rows.
* **Axes**: Y is up; a character faces +Z and its left is +X.

The functions the torch twin shares (``normalize``, ``mul``, ``conj``, ``inv_mul``, ``rotate``, ``inv_rotate``,
``from_matrix``, ``from_2axis_matrix``, ``from_2axis``, ``between``, ``unroll``, ``from_yaw``) take torch tensors
too and then compute in torch (:mod:`jaxcontact.core.xp`); anything else becomes a JAX array.

Every function broadcasts over leading axes, keeps the input dtype (float32 by default, float64 when
x64 is enabled), and has finite gradients at the identity and at zero vectors: divisions by a norm and
square roots go through the "double where" pattern.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from .xp import asarray as _asarray
from .xp import cross as _cross
from .xp import namespace as _ns

__all__ = [
    "EULER_ORDERS",
    "identity",
    "mul",
    "conj",
    "inv",
    "inv_mul",
    "mul_inv",
    "rotate",
    "inv_rotate",
    "normalize",
    "to_matrix",
    "from_matrix",
    "from_euler",
    "to_euler",
    "from_axis_angle",
    "exp",
    "log",
    "slerp",
    "between",
    "to_2axis",
    "from_2axis",
    "from_2axis_matrix",
    "unroll",
    "yaw",
    "from_yaw",
    "safe_norm",
    "check_order",
    "np_from_euler",
    "np_to_euler",
    "np_mul",
    "np_rotate",
]

EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_AXIS = {"X": 0, "Y": 1, "Z": 2}


# --------------------------------------------------------------------------- safe primitives


def _safe_sqrt(x, xp=jnp):
    """sqrt with a finite (zero) gradient at and below zero."""
    pos = x > 0
    return xp.where(pos, xp.sqrt(xp.where(pos, x, 1)), 0)


def safe_norm(v, axis=-1, keepdims=False):
    """Euclidean norm whose gradient is zero (not NaN) at the zero vector."""
    return _safe_sqrt(jnp.sum(v * v, axis=axis, keepdims=keepdims))


def _safe_normalize(v, xp=jnp, eps=0.0):
    sq = xp.sum(v * v, axis=-1, keepdims=True)
    ok = sq > eps * eps
    n = xp.sqrt(xp.where(ok, sq, 1))
    return xp.where(ok, v / n, xp.zeros_like(v))


def normalize(x):
    """Scale the last axis to unit length; a zero vector stays zero (with zero gradient)."""
    xp = _ns(x)
    return _safe_normalize(_asarray(xp, x), xp)


# --------------------------------------------------------------------------- basic algebra


def identity(shape=(), dtype=None):
    """Identity quaternions of the given leading shape."""
    q = jnp.zeros(tuple(shape) + (4,), dtype=dtype)
    return q.at[..., 0].set(1)


def _mul(a, b, xp):
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return xp.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def mul(a, b):
    """Hamilton product ``a ⊗ b``: rotate by ``b`` first, then by ``a``. Broadcasts."""
    xp = _ns(a, b)
    return _mul(_asarray(xp, a), _asarray(xp, b), xp)


def conj(q):
    """Conjugate ``(w, -x, -y, -z)``."""
    xp = _ns(q)
    q = _asarray(xp, q)
    return q * _asarray(xp, [1, -1, -1, -1], dtype=q.dtype)


def inv(q):
    """Inverse rotation. For unit quaternions this equals ``conj``; general quaternions are divided by
    their squared norm (a zero quaternion gives zero)."""
    q = jnp.asarray(q)
    sq = jnp.sum(q * q, axis=-1, keepdims=True)
    ok = sq > 0
    return jnp.where(ok, conj(q) / jnp.where(ok, sq, 1), 0)


def inv_mul(a, b):
    """``inv(a) ⊗ b`` for unit quaternions (the rotation of ``b`` relative to ``a``)."""
    return mul(conj(a), b)


def mul_inv(a, b):
    """``a ⊗ inv(b)`` for unit quaternions."""
    return mul(a, conj(b))


def _rotate(q, v, xp):
    w = q[..., :1]
    u = q[..., 1:]
    t = 2 * _cross(u, v, xp)
    return v + w * t + _cross(u, t, xp)


def rotate(q, v):
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4). Broadcasts."""
    xp = _ns(q, v)
    q = _asarray(xp, q)
    v = _asarray(xp, v)
    shape = tuple(np.broadcast_shapes(tuple(q.shape[:-1]), tuple(v.shape[:-1])))
    q = xp.broadcast_to(q, shape + (4,))
    v = xp.broadcast_to(v, shape + (3,))
    return _rotate(q, v, xp)


def inv_rotate(q, v):
    """Rotate vectors by the inverse of unit quaternions ``q``."""
    return rotate(conj(q), v)


# --------------------------------------------------------------------------- matrices


def _to_matrix(q, xp):
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    rows = [
        [1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)],
        [2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)],
        [2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)],
    ]
    return xp.stack([xp.stack(r, axis=-1) for r in rows], axis=-2)


def to_matrix(q):
    """Unit quaternion (..., 4) → rotation matrix (..., 3, 3)."""
    return _to_matrix(jnp.asarray(q), jnp)


def _from_matrix(m, xp):
    # Shepperd's method: build the four candidate quaternions, each well conditioned where its
    # leading component is the largest, and pick the best one per element.
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    t0 = 1 + m00 + m11 + m22
    t1 = 1 + m00 - m11 - m22
    t2 = 1 - m00 + m11 - m22
    t3 = 1 - m00 - m11 + m22
    cands = xp.stack(
        [
            xp.stack([t0, m21 - m12, m02 - m20, m10 - m01], axis=-1),
            xp.stack([m21 - m12, t1, m01 + m10, m02 + m20], axis=-1),
            xp.stack([m02 - m20, m01 + m10, t2, m12 + m21], axis=-1),
            xp.stack([m10 - m01, m02 + m20, m12 + m21, t3], axis=-1),
        ],
        axis=-2,
    )  # (..., 4, 4)
    ts = xp.stack([t0, t1, t2, t3], axis=-1)
    best = xp.argmax(ts, axis=-1)
    onehot = xp.astype(xp.arange(4) == best[..., None], m.dtype)
    q = xp.sum(cands * onehot[..., :, None], axis=-2)
    t = xp.sum(ts * onehot, axis=-1)
    q = q * (0.5 / _safe_sqrt(xp.where(t > 0, t, 1), xp))[..., None]
    # canonical sign: w >= 0
    return xp.where(q[..., :1] < 0, -q, q)


def from_matrix(m):
    """Rotation matrix (..., 3, 3) → unit quaternion (..., 4) with ``w >= 0``. Accurate near π."""
    xp = _ns(m)
    return _from_matrix(_asarray(xp, m), xp)


# --------------------------------------------------------------------------- Euler angles


def _axis_quat(angle, axis, xp):
    half = 0.5 * angle
    c, s = xp.cos(half), xp.sin(half)
    zero = xp.zeros_like(angle)
    comps = [c, zero, zero, zero]
    comps[1 + axis] = s
    return xp.stack(comps, axis=-1)


def check_order(order):
    if not isinstance(order, str) or order.upper() not in EULER_ORDERS:
        raise ValueError(f"Euler order must be one of {EULER_ORDERS}, got {order!r}")
    return order.upper()


def _from_euler(e, order, xp):
    order = check_order(order)
    q = _axis_quat(e[..., 0], _AXIS[order[0]], xp)
    q = _mul(q, _axis_quat(e[..., 1], _AXIS[order[1]], xp), xp)
    return _mul(q, _axis_quat(e[..., 2], _AXIS[order[2]], xp), xp)


def from_euler(e, order):
    """Intrinsic Euler angles (..., 3) in radians, in ``order`` (e.g. ``"ZXY"``: R = Rz·Rx·Ry) →
    unit quaternion (..., 4)."""
    return _from_euler(jnp.asarray(e), order, jnp)


def _to_euler(q, order, xp):
    # Direct quaternion → Euler conversion (Bernardes & Viollet 2022), accurate near gimbal lock.
    # Intrinsic "ABC" equals extrinsic "CBA" with the angles reversed.
    order = check_order(order)
    i, j, k = (_AXIS[ch] for ch in reversed(order))
    eps = (i - j) * (j - k) * (k - i) / 2  # Levi-Civita sign of (i, j, k)
    w = q[..., 0]
    qi, qj, qk = q[..., 1 + i], q[..., 1 + j], q[..., 1 + k]
    a = w - qj
    b = qi + qk * eps
    c = qj + w
    d = qk * eps - qi
    n_ab = _safe_sqrt(a * a + b * b, xp)
    n_cd = _safe_sqrt(c * c + d * d, xp)
    theta2 = 2 * xp.arctan2(n_cd, n_ab)
    tiny = 1e-12
    lock0 = xp.abs(theta2) < tiny  # c, d ≈ 0
    lockpi = xp.abs(theta2 - xp.pi) < tiny  # a, b ≈ 0
    # keep atan2 away from (0, 0) so its gradient stays finite
    theta_p = xp.arctan2(xp.where(lockpi, 0, b), xp.where(lockpi, 1, a))
    theta_m = xp.arctan2(xp.where(lock0, 0, d), xp.where(lock0, 1, c))
    theta_p = xp.where(lockpi, theta_m, theta_p)
    theta_m = xp.where(lock0, theta_p, theta_m)
    theta1 = theta_p - theta_m
    theta3 = theta_p + theta_m
    theta3 = eps * theta3
    theta2 = theta2 - xp.pi / 2
    wrap = lambda x: xp.arctan2(xp.sin(x), xp.cos(x))  # noqa: E731
    return xp.stack([wrap(theta3), theta2, wrap(theta1)], axis=-1)


def to_euler(q, order):
    """Unit quaternion (..., 4) → intrinsic Euler angles (..., 3) in radians for ``order``.
    The middle angle lies in [-π/2, π/2]; at gimbal lock the third angle is set to zero."""
    return _to_euler(jnp.asarray(q), order, jnp)


# --------------------------------------------------------------------------- exp / log / slerp


def exp(rotvec):
    """Rotation vector (axis × angle, radians) (..., 3) → unit quaternion (..., 4)."""
    v = jnp.asarray(rotvec)
    sq = jnp.sum(v * v, axis=-1, keepdims=True)
    small = sq < 1e-12
    safe_sq = jnp.where(small, 1, sq)
    angle = jnp.sqrt(safe_sq)
    half = 0.5 * angle
    # sin(θ/2)/θ, with its Taylor series near zero
    k = jnp.where(small, 0.5 - sq / 48.0, jnp.sin(half) / angle)
    w = jnp.where(small, 1 - sq / 8.0, jnp.cos(half))
    return jnp.concatenate([w, v * k], axis=-1)


def log(q):
    """Unit quaternion (..., 4) → rotation vector (..., 3) with angle in [0, π] (the shorter way)."""
    q = jnp.asarray(q)
    q = jnp.where(q[..., :1] < 0, -q, q)
    w = q[..., :1]
    u = q[..., 1:]
    sq = jnp.sum(u * u, axis=-1, keepdims=True)
    small = sq < 1e-12
    n = jnp.sqrt(jnp.where(small, 1, sq))
    angle = 2 * jnp.arctan2(n, w)
    # angle / |u|, with 2/w (1 - |u|^2 / (3 w^2)) near zero
    w_safe = jnp.where(small, w, 1)
    k = jnp.where(small, 2 / w_safe * (1 - sq / (3 * w_safe * w_safe)), angle / n)
    return u * k


def from_axis_angle(axis, angle):
    """Unit axis (..., 3) and angle (...) in radians → unit quaternion."""
    axis = normalize(jnp.asarray(axis))
    angle = jnp.asarray(angle)[..., None]
    return jnp.concatenate([jnp.cos(angle / 2), axis * jnp.sin(angle / 2)], axis=-1)


def slerp(q0, q1, t):
    """Spherical linear interpolation from ``q0`` (t = 0) to ``q1`` (t = 1) along the shorter arc.
    ``t`` broadcasts against the leading axes."""
    q0 = jnp.asarray(q0)
    q1 = jnp.asarray(q1)
    t = jnp.asarray(t)[..., None]
    return mul(q0, exp(t * log(inv_mul(q0, q1))))


def between(u, v):
    """Shortest rotation taking direction ``u`` to direction ``v`` (..., 3) → (..., 4).
    Zero vectors give the identity; opposite vectors give a half turn about an axis orthogonal to u."""
    xp = _ns(u, v)
    u = normalize(_asarray(xp, u))
    v = normalize(_asarray(xp, v))
    u, v = xp.broadcast_arrays(u, v)
    d = xp.sum(u * v, axis=-1, keepdims=True)
    c = _cross(u, v, xp)
    # antiparallel: choose an axis orthogonal to u (cross with the basis vector least aligned with u)
    ax = xp.abs(u)
    pick_x = (ax[..., 0:1] <= ax[..., 1:2]) & (ax[..., 0:1] <= ax[..., 2:3])
    pick_y = (~pick_x) & (ax[..., 1:2] <= ax[..., 2:3])
    e = lambda *c: _asarray(xp, c, dtype=u.dtype)  # noqa: E731
    basis = xp.where(pick_x, e(1.0, 0, 0), xp.where(pick_y, e(0, 1.0, 0), e(0, 0, 1.0)))
    ortho = normalize(_cross(u, basis, xp))
    zero_in = xp.sum(u * u, axis=-1, keepdims=True) == 0
    zero_in = zero_in | (xp.sum(v * v, axis=-1, keepdims=True) == 0)
    anti = (d < -1 + 1e-7) & ~zero_in
    q = xp.concat([1 + d, c], axis=-1)
    q = xp.where(anti, xp.concat([xp.zeros_like(d), ortho], axis=-1), q)
    q = xp.where(zero_in, e(1.0, 0, 0, 0), q)
    return normalize(q)


# --------------------------------------------------------------------------- 2-axis form


def to_2axis(q):
    """Unit quaternion (..., 4) → (..., 6): the rotation matrix's z column (forward) then y column (up)."""
    q = jnp.asarray(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    fwd = jnp.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=-1)
    up = jnp.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], axis=-1)
    return jnp.concatenate([fwd, up], axis=-1)


def from_2axis_matrix(f):
    """(..., 6) forward (z column) and up (y column) → rotation matrix (..., 3, 3), by Gram-Schmidt:
    z = normalise(forward), y = normalise(up − (up·z) z), x = y × z. Exact for a valid rotation."""
    xp = _ns(f)
    f = _asarray(xp, f)
    z = normalize(f[..., :3])
    up = f[..., 3:]
    y = normalize(up - xp.sum(up * z, axis=-1, keepdims=True) * z)
    x = _cross(y, z, xp)
    return xp.stack([x, y, z], axis=-1)


def from_2axis(f):
    """(..., 6) 2-axis form → unit quaternion (..., 4). Inverse of ``to_2axis`` up to sign."""
    return from_matrix(from_2axis_matrix(f))


# --------------------------------------------------------------------------- time series / yaw


def unroll(q, axis=0):
    """Flip signs along ``axis`` (time) so consecutive quaternions lie in one hemisphere
    (dot(q_t, q_{t-1}) >= 0). The first frame keeps its sign."""
    xp = _ns(q)
    q = xp.moveaxis(_asarray(xp, q), axis, 0)
    d = xp.sum(q[1:] * q[:-1], axis=-1, keepdims=True)
    flips = xp.astype(xp.where(d < 0, -1.0, 1.0), q.dtype)
    signs = xp.concat([xp.ones_like(flips[:1]), xp.cumulative_prod(flips, axis=0)], axis=0)
    return xp.moveaxis(q * signs, 0, axis)


def from_yaw(theta):
    """Rotation about +Y by ``theta`` radians (...) → (..., 4)."""
    xp = _ns(theta)
    theta = _asarray(xp, theta)
    zero = xp.zeros_like(theta)
    return xp.stack([xp.cos(theta / 2), zero, xp.sin(theta / 2), zero], axis=-1)


def yaw(q):
    """Heading angle (radians) of the rotated +Z axis in the ground plane: atan2(fwd_x, fwd_z)."""
    f = to_2axis(q)
    return jnp.arctan2(f[..., 0], f[..., 2])


# numpy twins of the conversions the (numpy) BVH reader and writer need, sharing the code above
def np_mul(a, b):
    """``mul`` in numpy (float64 unless given otherwise)."""
    import numpy as np

    return _mul(np.asarray(a), np.asarray(b), np)


def np_rotate(q, v):
    """``rotate`` in numpy."""
    import numpy as np

    return _rotate(np.asarray(q), np.asarray(v), np)


def np_from_euler(e, order):
    """``from_euler`` in numpy float64 (for the BVH reader)."""
    import numpy as np

    return _from_euler(np.asarray(e, dtype=np.float64), order, np)


def np_to_euler(q, order):
    """``to_euler`` in numpy float64 (for the BVH writer)."""
    import numpy as np

    return _to_euler(np.asarray(q, dtype=np.float64), order, np)
