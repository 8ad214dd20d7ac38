"""Control through the hip signal (main paper §4, Eq. 6): contact editing without a reference motion,
speed scaling, hip replacement and projection, as pure functions of the model pytrees and arrays.

The contact edit solves, over the hip signal ĥ ``(T, 3)`` from ĥ = h,

    min  λ ‖proj(ĥ) − proj(h)‖² + ‖f_δ(ĥ) − c_t‖² + σ ‖ĥ − h‖²

with ``proj`` the integrated ground path (:func:`jaxcontact.representation.integrate_hip`) and f_δ's
*smooth* probability (:func:`jaxcontact.fdelta.probability`; the paper's HardSigmoid has a zero gradient
wherever it saturates, so a solve through it would stop at once). The objective is a sum of squares, solved
by Optimistix (Levenberg-Marquardt by default; Gauss-Newton, BFGS or Adam selectable) with ``throw=False``:
the report carries the solver's result code, and a failed or unfinished solve is reported as such. The motion
is then decoded as D(z, ĥ) with the clip's own latent (the posterior mean of each training-length window).
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax
import optimistix as optx

from ..core.batching import crossfade_ramp, window_starts
from ..fdelta.model import ContactModel, predict, probability
from ..manifold.model import ManifoldModel, decode, encode, flat
from ..representation.features import gaussian_smooth, integrate_hip

__all__ = ["SOLVERS", "RESULT_NAMES", "EditReport", "eq6_loss", "smooth_change", "edit_hip", "decode_along", "edit_contacts", "scale_speed",
           "replace_hip"]

SOLVERS = ("lm", "gauss-newton", "bfgs", "adam")
# Optimistix's outcomes, by name; an EditReport's ``result`` indexes this tuple (0: successful)
RESULT_NAMES = tuple(n for n in ("successful", "max_steps_reached", "nonlinear_max_steps_reached",
                                 "nonlinear_divergence", "nonfinite", "nonfinite_input", "singular", "breakdown",
                                 "stagnation", "conlim") if hasattr(optx.RESULTS, n))


class EditReport(NamedTuple):
    """What the solve did (arrays, so the report is returned from jitted and vmapped calls).

    ``result``: Optimistix's outcome as an index into :data:`RESULT_NAMES` (0 = successful); ``steps``: iterations taken;
    ``loss_before`` / ``loss_after``: the objective solved (see ``smoothing``) at h and at ĥ; ``converged``: ``result == 0``;
    ``agreement``: the share of frames and legs whose f_δ state at ĥ is the target's. A solver can stop
    successfully at a local minimum that does not reach the pattern: judge a solve by both."""

    result: jax.Array
    steps: jax.Array
    loss_before: jax.Array
    loss_after: jax.Array
    converged: jax.Array
    agreement: jax.Array


def _solver(name: str, rtol: float, atol: float):
    if name == "lm":
        return optx.LevenbergMarquardt(rtol=rtol, atol=atol)
    if name == "gauss-newton":
        return optx.GaussNewton(rtol=rtol, atol=atol)
    if name == "bfgs":
        return optx.BFGS(rtol=rtol, atol=atol)
    if name == "adam":
        return optx.OptaxMinimiser(optax.adam(1e-2), rtol=rtol, atol=atol)
    raise ValueError(f"solver must be one of {SOLVERS}, got {name!r}")


def _residuals(h_hat, args):
    """Eq. 6 as residuals whose squared sum is the objective (the change term in the hip's own units)."""
    fdelta, h, target, lam, sigma = args
    p_hat, _ = integrate_hip(h_hat)
    p, _ = integrate_hip(h)
    return (jnp.sqrt(lam) * (p_hat[..., [0, 2]] - p[..., [0, 2]]),
            probability(fdelta, h_hat) - target,
            jnp.sqrt(sigma) * (h_hat - h))


def smooth_change(fdelta: ContactModel, delta, smoothing: float):
    """The hip change a smooth edit makes: ``delta (T, 3)`` in units of f_δ's hip std, Gaussian-smoothed over
    ``smoothing`` frames (σ of the kernel)."""
    return gaussian_smooth(delta, smoothing, axis=-2) * fdelta.hip_std


def _smooth_residuals(delta, args):
    """Eq. 6 over smooth hip changes ĥ = h + G∗δ·std (the change term in std units)."""
    fdelta, h, target, lam, sigma, smoothing = args
    d = smooth_change(fdelta, delta, smoothing)
    r = _residuals(h + d, (fdelta, h, target, lam, 0.0))
    return r[0], r[1], jnp.sqrt(sigma) * d / fdelta.hip_std


def eq6_loss(fdelta: ContactModel, h_hat, h, target, lam, sigma):
    """The Eq. 6 objective at ĥ as the paper writes it, the change term in the hip's own units (a scalar)."""
    return sum(jnp.sum(r * r) for r in _residuals(h_hat, (fdelta, h, target, lam, sigma)))


@partial(jax.jit, static_argnames=("solver", "max_steps", "rtol", "atol", "smoothing"))
def edit_hip(fdelta: ContactModel, h, target, lam=1e-1, sigma=1e-2, *, smoothing=3.0, solver="lm", max_steps=256,
             rtol=1e-5, atol=1e-6):
    """Solve Eq. 6 for the hip signal ``h (T, 3)`` and a target pattern ``(T, 2)`` (0/1, left first):
    ``(ĥ, EditReport)``.

    ``smoothing`` 0 is the paper's problem: ĥ free per frame, σ‖ĥ − h‖² in the hip's own units. There f_δ is
    satisfied by hip changes of about 0.1 cm per frame that the manifold does not follow
    (``experiments/results/control/first-look/``). ``smoothing`` > 0 (the default, 3 frames; a departure
    from the paper) searches smooth changes only, ĥ = h + G∗δ·std with G a Gaussian of that many frames and
    δ in units of f_δ's hip std, and σ weighs the change in those units. λ, σ and the tolerances are
    provisional until a recorded sweep on validation clips chooses them."""
    h = jnp.asarray(h)
    target = jnp.asarray(target, h.dtype)
    if target.shape != h.shape[:-1] + (2,):
        raise ValueError(f"target must be {h.shape[:-1] + (2,)} for a hip signal of shape {h.shape}, got {target.shape}")
    args = (fdelta, h, target, jnp.asarray(lam, h.dtype), jnp.asarray(sigma, h.dtype))
    if smoothing > 0:
        sargs = args + (float(smoothing),)
        sol = optx.least_squares(_smooth_residuals, _solver(solver, rtol, atol), jnp.zeros_like(h), args=sargs,
                                 max_steps=max_steps, throw=False)
        h_hat = h + smooth_change(fdelta, sol.value, smoothing)
        loss = lambda d: sum(jnp.sum(r * r) for r in _smooth_residuals(d, sargs))  # noqa: E731
        before, after = loss(jnp.zeros_like(h)), loss(sol.value)
    else:
        sol = optx.least_squares(_residuals, _solver(solver, rtol, atol), h, args=args, max_steps=max_steps,
                                 throw=False)
        h_hat = sol.value
        before, after = eq6_loss(fdelta, h, *args[1:]), eq6_loss(fdelta, h_hat, *args[1:])
    code = jnp.argmax(jnp.stack([sol.result == getattr(optx.RESULTS, n) for n in RESULT_NAMES])).astype(jnp.int32)
    agreement = jnp.mean(predict(fdelta, h_hat) == (target > 0.5))
    return h_hat, EditReport(code, jnp.asarray(sol.stats["num_steps"]), before, after, code == 0, agreement)


def decode_along(manifold: ManifoldModel, features, hip, new_hip):
    """D(z, ĥ) for a clip of any length: each training-length window's latent is the posterior mean of the
    clip's own features (with its own hip), decoded along ``new_hip``; windows cross-fade as in
    :func:`jaxcontact.manifold.project_clip`. ``features (F, 12·J)`` or ``(F, J, 12)``, hips ``(F, 3)`` →
    ``(F, 12·J)``. Pure and jit-able (the window layout depends on F only)."""
    x = flat(manifold, features)
    F, T = x.shape[0], manifold.window
    if F < T:
        pad = lambda a: jnp.concatenate([a, jnp.repeat(a[-1:], T - F, axis=0)])  # noqa: E731
        return decode_along(manifold, pad(x), pad(jnp.asarray(hip)), pad(jnp.asarray(new_hip)))[:F]
    ramp = crossfade_ramp(T)
    out = jnp.zeros_like(x)
    weight = np.zeros(F, np.float32)
    for s in window_starts(F, T):
        mu, _ = encode(manifold, x[s : s + T], hip[s : s + T])
        y = decode(manifold, mu, new_hip[s : s + T])
        out = out.at[s : s + T].add(y * ramp[:, None])
        weight[s : s + T] += ramp
    return out / weight[:, None]


@partial(jax.jit, static_argnames=("solver", "max_steps", "smoothing"))
def edit_contacts(manifold: ManifoldModel, fdelta: ContactModel, features, hip, target, lam=1e-1, sigma=1e-2, *,
                  smoothing=3.0, solver="lm", max_steps=256):
    """Reference-free contact editing (Eq. 6): a clip's features ``(F, 12·J)`` or ``(F, J, 12)`` and hip
    ``(F, 3)`` and a target pattern ``(F, 2)`` → ``(features (F, 12·J), ĥ (F, 3), predicted contacts (F, 2),
    EditReport)``; reconstruct with :func:`jaxcontact.decode_clip` along ĥ."""
    h_hat, report = edit_hip(fdelta, hip, target, lam, sigma, smoothing=smoothing, solver=solver, max_steps=max_steps)
    return decode_along(manifold, features, hip, h_hat), h_hat, predict(fdelta, h_hat), report


def scale_speed(hip, s):
    """The hip's ground speed (v_x, v_z) scaled by ``s``, the turning rate ω_y kept."""
    hip = jnp.asarray(hip)
    return hip.at[..., :2].multiply(s)


def replace_hip(hip, other):
    """Another motion's hip signal for a clip of ``len(hip)`` frames: the first frames of ``other`` (a clear
    error when it is shorter)."""
    F, G = np.shape(hip)[0], np.shape(other)[0]
    if G < F:
        raise ValueError(f"the other motion's hip has {G} frames, fewer than the clip's {F} (at 30 fps)")
    return jnp.asarray(other)[:F]


decode_along_jit = jax.jit(decode_along)  # compiled once per model and clip length
