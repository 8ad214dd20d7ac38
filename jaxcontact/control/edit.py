"""Control through the hip signal (main paper §4, Eq. 6): contact editing without a reference motion,
speed scaling, hip replacement and projection, as pure functions of the model pytrees and arrays.

The contact edit solves, over the hip signal ĥ ``(T, 3)`` (the paper: from ĥ = h; by default here from
:func:`shifted_start`, with smooth changes, see :func:`edit_hip`),

    min  λ ‖proj(ĥ) − proj(h)‖² + ‖f_δ(ĥ) − c_t‖² + σ ‖ĥ − ĥ₀‖²      (ĥ₀ the start; the paper's ĥ₀ = h)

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
import optimistix as optx
from jax.custom_derivatives import SymbolicZero

from ..core.batching import crossfade_ramp, window_starts
from ..fdelta.model import ContactModel, predict, probability
from ..manifold.model import ManifoldModel, decode, encode, flat
from ..representation.features import gaussian_smooth, integrate_hip

__all__ = ["SOLVERS", "STARTS", "RESULT_NAMES", "EditReport", "eq6_loss", "smooth_change", "change_basis", "knots", "shifted_start", "edit_hip", "decode_along", "window_latents", "decode_latents", "edit_contacts", "scale_speed",
           "replace_hip"]

SOLVERS = ("lm", "gauss-newton", "bfgs", "adam")
# Optimistix's outcomes, by name; an EditReport's ``result`` indexes this tuple (0: successful)
RESULT_NAMES = tuple(n for n in ("successful", "max_steps_reached", "nonlinear_max_steps_reached",
                                 "nonlinear_divergence", "nonfinite", "nonfinite_input", "singular", "breakdown",
                                 "stagnation", "conlim") if hasattr(optx.RESULTS, n))


class EditReport(NamedTuple):
    """What the solve did (arrays, so the report is returned from jitted and vmapped calls).

    ``result``: Optimistix's outcome as an index into :data:`RESULT_NAMES` (0 = successful); ``steps``: iterations taken;
    ``loss_before`` / ``loss_after``: the objective solved (see ``smoothing``) at h and at ĥ; ``agreement``: the share
    of frames and legs whose f_δ state at ĥ is the target's; ``reached``: ``agreement`` at least the solve's
    ``reach`` (0.95 by default); ``converged``: the solver succeeded *and* reached the pattern. A least-squares
    solver stops "successfully" at a local minimum that does not reach the pattern (asked for both feet in the
    air at every other frame, Levenberg-Marquardt stops with 55 % agreement): that is not convergence here."""

    result: jax.Array
    steps: jax.Array
    loss_before: jax.Array
    loss_after: jax.Array
    converged: jax.Array
    agreement: jax.Array
    reached: jax.Array


def _solver(name: str, rtol: float, atol: float):
    if name == "lm":
        return optx.LevenbergMarquardt(rtol=rtol, atol=atol)
    if name == "gauss-newton":
        return optx.GaussNewton(rtol=rtol, atol=atol)
    if name == "bfgs":
        return optx.BFGS(rtol=rtol, atol=atol)
    if name == "adam":  # optax only for this solver: the hip controls and the Eq. 6 solve do without it
        import optax

        return optx.OptaxMinimiser(optax.adam(1e-2), rtol=rtol, atol=atol)
    raise ValueError(f"solver must be one of {SOLVERS}, got {name!r}")


def _residuals(h_hat, args, prob=None):
    """Eq. 6 as residuals whose squared sum is the objective (the change term in the hip's own units); ``prob``:
    f_δ's probability at ĥ where the caller has it (default: computed here)."""
    fdelta, h, target, lam, sigma = args
    p_hat, _ = integrate_hip(h_hat)
    p, _ = integrate_hip(h)
    err = (probability(fdelta, h_hat) if prob is None else prob) - target
    return (jnp.sqrt(lam) * (p_hat[..., [0, 2]] - p[..., [0, 2]]), err, jnp.sqrt(sigma) * (h_hat - h))


def knots(frames: int, smoothing: float) -> np.ndarray:
    """The frames a smooth change is set at: every ``max(1, int(smoothing))`` frames, and the last frame."""
    k = np.arange(0, frames, max(1, int(smoothing)))
    return k if k[-1] == frames - 1 else np.append(k, frames - 1)


def change_basis(frames: int, smoothing: float) -> np.ndarray:
    """``(T, K)`` numpy: column k is a unit impulse at the k-th of the :func:`knots`, Gaussian-smoothed over
    ``smoothing`` frames (σ; edges replicated, as :func:`jaxcontact.representation.gaussian_smooth`)."""
    k = knots(frames, smoothing)
    radius = int(np.ceil(3 * smoothing))
    w = np.exp(-0.5 * (np.arange(-radius, radius + 1) / smoothing) ** 2)
    w /= w.sum()
    src = np.clip(np.arange(frames)[:, None] + np.arange(-radius, radius + 1)[None, :], 0, frames - 1)  # (T, R)
    impulses = np.zeros((frames, len(k)))
    impulses[k, np.arange(len(k))] = 1.0
    return np.einsum("tr,trk->tk", np.broadcast_to(w, src.shape), impulses[src]).astype(np.float32)


def smooth_change(fdelta: ContactModel, delta, frames: int, smoothing: float):
    """The hip change ``(T, 3)`` of a smooth edit: ``delta (K, 3)``, one row per knot in units of f_δ's hip
    std, through :func:`change_basis` (T = ``frames``)."""
    return jnp.asarray(change_basis(frames, smoothing)) @ delta * fdelta.hip_std


def receptive_radius(fdelta: ContactModel) -> int:
    """The frames either side of an input frame that f_δ's output can depend on: the sum of its convolutions'
    half-widths (reflect padding folds the edges back inside the same band)."""
    return int(sum(max((k - 1) // 2, k - 1 - (k - 1) // 2) for k in fdelta.config.kernels))


def column_groups(basis: np.ndarray, radius: int) -> tuple[np.ndarray, int, np.ndarray]:
    """Group the columns of a banded change basis ``(T, K)`` so that no two columns in a group reach the same
    output frame of a map whose outputs depend on inputs within ``radius`` frames: ``(group (K,), groups, reach
    (T, K) bool)``, ``reach`` the output frames each column can move. One tangent per group and hip channel
    then gives every column of the Jacobian (greedily, in frame order: a few dozen tangents instead of 3·K)."""
    T, K = basis.shape
    nz = basis != 0
    lo = np.array([max(int(np.argmax(nz[:, k])) - radius, 0) for k in range(K)])
    hi = np.array([min(T - 1 - int(np.argmax(nz[::-1, k])) + radius, T - 1) for k in range(K)])
    group, last = np.zeros(K, np.int64), []  # last: the highest output frame each group reaches so far
    for k in np.argsort(lo, kind="stable"):
        g = next((g for g, h in enumerate(last) if h < lo[k]), len(last))
        if g == len(last):
            last.append(-1)
        group[k], last[g] = g, hi[k]
    reach = (np.arange(T)[:, None] >= lo[None]) & (np.arange(T)[:, None] <= hi[None])
    return group, len(last), reach


@partial(jax.custom_jvp, nondiff_argnums=(3,))
def _probability_along(fdelta: ContactModel, h0, delta, smoothing: float):
    """f_δ's smooth probability ``(T, 2)`` along ĥ = ĥ₀ + G∗δ·std (:func:`smooth_change`). Its derivative in δ
    is f_δ's banded Jacobian, built from one tangent per group of :func:`column_groups` rather than one per
    column: the same numbers (the grouped columns never share an output frame), a sixth of the work of each
    Levenberg-Marquardt step's Jacobian on a walk."""
    return probability(fdelta, h0 + smooth_change(fdelta, delta, h0.shape[-2], smoothing))


def _probability_along_jvp(smoothing, primals, tangents):
    fdelta, h0, delta = primals
    t_fdelta, t_h0, t_delta = tangents
    T, (K, C) = h0.shape[-2], delta.shape
    group, groups, reach = column_groups(change_basis(T, smoothing), receptive_radius(fdelta))
    f = lambda fd, hh, d: probability(fd, hh + smooth_change(fd, d, T, smoothing))  # noqa: E731
    # seeds (groups·C, K, C): seed (g, c) is 1 at channel c of every knot of group g
    seeds = np.zeros((groups, C, K, C), np.float32)
    seeds[group, :, np.arange(K), :] = np.eye(C, dtype=np.float32)[None]
    seeds = jnp.asarray(seeds.reshape(groups * C, K, C), delta.dtype)
    y, cols = jax.vmap(lambda s: jax.jvp(lambda d: f(fdelta, h0, d), (delta,), (s,)), out_axes=(None, 0))(seeds)
    cols = cols.reshape(groups, C, T, -1)
    zero = lambda t: all(isinstance(x, SymbolicZero) for x in jax.tree_util.tree_leaves(  # noqa: E731
        t, is_leaf=lambda x: isinstance(x, SymbolicZero)))
    out = jnp.zeros_like(y)
    if not zero(t_delta):
        # column (k, c) of the Jacobian: its group's tangent on the frames it reaches, zero elsewhere
        jac = cols[jnp.asarray(group)] * jnp.asarray(reach.T, cols.dtype)[:, None, :, None]  # (K, C, T, 2)
        out = out + jnp.einsum("kcto,kc->to", jac, t_delta)
    if not (zero(t_fdelta) and zero(t_h0)):  # f_δ's parameters or the start moved too: their part as usual
        inst = lambda p, t: jax.tree_util.tree_map(  # noqa: E731
            lambda a, b: jnp.zeros_like(a) if isinstance(b, SymbolicZero) else b, p, t,
            is_leaf=lambda x: isinstance(x, SymbolicZero))
        out = out + jax.jvp(lambda fd, hh: f(fd, hh, delta), (fdelta, h0), (inst(fdelta, t_fdelta), inst(h0, t_h0)))[1]
    return y, out


_probability_along.defjvp(_probability_along_jvp, symbolic_zeros=True)


def _smooth_residuals(delta, args):
    """Eq. 6 over smooth hip changes ĥ = ĥ₀ + G∗δ·std from the start ĥ₀ (the change from h in std units)."""
    fdelta, h, target, lam, sigma, smoothing, h0 = args
    h_hat = h0 + smooth_change(fdelta, delta, h0.shape[-2], smoothing)
    # f_δ(ĥ) through _probability_along, whose Jacobian in δ is built banded
    r = _residuals(h_hat, (fdelta, h, target, lam, 0.0), prob=_probability_along(fdelta, h0, delta, smoothing))
    return r[0], r[1], jnp.sqrt(sigma) * (h_hat - h0) / fdelta.hip_std


@partial(jax.jit, static_argnames=("max_shift", "lowpass"))
def shifted_start(fdelta: ContactModel, h, target, max_shift: int = 30, lowpass: float = 12.0):
    """A start for the solve that is already near the pattern: the input hip ``h (T, 3)`` shifted in time
    (edges held) by the shift in ±``max_shift`` frames whose f_δ states best agree with ``target (T, 2)``
    (ties to the smallest shift; 0 keeps h), with its low frequencies (a Gaussian of ``lowpass`` frames,
    about half a stride) taken from h, so the gait phase moves and the path stays.

    Switching the leading leg of a walk is a shift by one step in time, a change far from h that a local
    solve from h does not find (``experiments/results/control/``)."""
    h = jnp.asarray(h)
    F = h.shape[-2]
    shifts = np.array(sorted(range(-max_shift, max_shift + 1), key=lambda s: (abs(s), s)))
    idx = np.clip(np.arange(F)[None, :] + shifts[:, None], 0, F - 1)  # (S, F)
    states = predict(fdelta, h)
    agree = jnp.mean(states[idx] == (jnp.asarray(target) > 0.5)[None], axis=(1, 2))
    h0 = h[jnp.asarray(idx)[jnp.argmax(agree)]]
    return h0 + gaussian_smooth(h - h0, lowpass, axis=-2)


def eq6_loss(fdelta: ContactModel, h_hat, h, target, lam, sigma):
    """The Eq. 6 objective at ĥ as the paper writes it, the change term in the hip's own units (a scalar)."""
    return sum(jnp.sum(r * r) for r in _residuals(h_hat, (fdelta, h, target, lam, sigma)))


STARTS = ("shift", "input")


@partial(jax.jit, static_argnames=("solver", "max_steps", "rtol", "atol", "smoothing", "start", "reach"))
def edit_hip(fdelta: ContactModel, h, target, lam=1e-3, sigma=1.0, *, smoothing=3.0, start="shift",
             solver="lm", max_steps=1024, rtol=1e-3, atol=1e-4, reach=0.95):
    """Solve Eq. 6 for the hip signal ``h (T, 3)`` and a target pattern ``(T, 2)`` (0/1, left first):
    ``(ĥ, EditReport)``.

    ``smoothing`` 0 is the paper's problem: ĥ free per frame, σ‖ĥ − h‖² in the hip's own units. There f_δ is
    satisfied by hip changes of about 0.1 cm per frame that the manifold does not follow
    (``experiments/results/control/first-look/``). ``smoothing`` > 0 (the default, 3 frames; a departure
    from the paper) searches smooth changes only, ĥ = ĥ₀ + G∗δ·std with G a Gaussian of that many frames and
    δ impulses at every ``int(smoothing)``-th frame (:func:`change_basis`; a third of the unknowns, which
    keeps the dense Levenberg-Marquardt step cheap on long clips) in units of f_δ's hip std; σ weighs the
    change from the start ĥ₀ in those units.

    ``start`` ``"input"`` is the paper's start ĥ = h; ``"shift"`` (the default, a departure) starts from
    :func:`shifted_start` (smooth mode only), and σ keeps ĥ near that start (a change term measured from h
    would pull the solve back to the input's gait phase). ``reach``: the share of frames and legs whose f_δ
    state must be the target's for the report to say ``converged``. ``rtol``, ``atol``: the solver's tolerances
    on the steps of δ and of the residuals (on walks, 1e-5 / 1e-6 change the final loss by under 0.1 % and take
    up to 5× the steps)."""
    h = jnp.asarray(h)
    target = jnp.asarray(target, h.dtype)
    if target.shape != h.shape[:-1] + (2,):
        raise ValueError(f"target must be {h.shape[:-1] + (2,)} for a hip signal of shape {h.shape}, got {target.shape}")
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    if start == "shift" and smoothing <= 0:
        raise ValueError("start='shift' needs smoothing > 0; the paper's per-frame problem starts from h (start='input')")
    args = (fdelta, h, target, jnp.asarray(lam, h.dtype), jnp.asarray(sigma, h.dtype))
    if smoothing > 0:
        h0 = shifted_start(fdelta, h, target) if start == "shift" else h
        sargs = args + (float(smoothing), h0)
        delta0 = jnp.zeros((len(knots(h.shape[-2], smoothing)), 3), h.dtype)
        sol = optx.least_squares(_smooth_residuals, _solver(solver, rtol, atol), delta0, args=sargs,
                                 max_steps=max_steps, throw=False)
        h_hat = h0 + smooth_change(fdelta, sol.value, h.shape[-2], smoothing)
        # the objective solved (the change term in std units), at h and at the solution
        loss = lambda x: (sum(jnp.sum(r * r) for r in _residuals(x, args[:4] + (0.0,)))  # noqa: E731
                          + sigma * jnp.sum(((x - h0) / fdelta.hip_std) ** 2))
        before, after = loss(h), loss(h_hat)
    else:
        sol = optx.least_squares(_residuals, _solver(solver, rtol, atol), h, args=args, max_steps=max_steps,
                                 throw=False)
        h_hat = sol.value
        loss = lambda x: sum(jnp.sum(r * r) for r in _residuals(x, args))  # noqa: E731
        before, after = loss(h), loss(h_hat)
    code = jnp.argmax(jnp.stack([sol.result == getattr(optx.RESULTS, n) for n in RESULT_NAMES])).astype(jnp.int32)
    agreement = jnp.mean(predict(fdelta, h_hat) == (target > 0.5))
    reached = agreement >= reach
    return h_hat, EditReport(code, jnp.asarray(sol.stats["num_steps"]), before, after, (code == 0) & reached, agreement,
                             reached)


def decode_along(manifold: ManifoldModel, features, hip, new_hip):
    """D(z, ĥ) for a clip of any length: each training-length window's latent is the posterior mean of the
    clip's own features (with its own hip), decoded along ``new_hip``; windows cross-fade as in
    :func:`jaxcontact.manifold.project_clip`. ``features (F, 12·J)`` or ``(F, J, 12)``, hips ``(F, 3)`` →
    ``(F, 12·J)``. Pure and jit-able (the window layout depends on F only)."""
    x = flat(manifold, features)
    F, T = x.shape[0], manifold.window
    for name, a in (("hip", hip), ("new_hip", new_hip)):
        if np.shape(a) != (F, 3):
            raise ValueError(f"decode_along: {name} must be ({F}, 3) for features of {F} frames, got {np.shape(a)}")
    if F < T:
        pad = lambda a: jnp.concatenate([a, jnp.repeat(a[-1:], T - F, axis=0)])  # noqa: E731
        return decode_along(manifold, pad(x), pad(jnp.asarray(hip)), pad(jnp.asarray(new_hip)))[:F]
    return decode_latents(manifold, window_latents(manifold, x, hip), jnp.asarray(new_hip))


def window_latents(manifold: ManifoldModel, features, hip):
    """The posterior mean of each half-overlapping training-length window of a clip (features ``(F, 12·J)``
    or ``(F, J, 12)``, hip ``(F, 3)``; F at least one window): ``(n, *latent)``, windows starting at
    :func:`~jaxcontact.core.batching.window_starts`."""
    x = flat(manifold, features)
    T, h = manifold.window, jnp.asarray(hip)
    starts = window_starts(x.shape[0], T)
    # one batched pass of the encoder over the stacked windows: one copy of it in a traced program, not one a window
    return encode(manifold, jnp.stack([x[s : s + T] for s in starts]), jnp.stack([h[s : s + T] for s in starts]))[0]


def decode_latents(manifold: ManifoldModel, mus, new_hip):
    """D(z, ĥ) of a clip of ``len(new_hip)`` frames (at least one window) with one latent per window
    (:func:`window_latents`), windows cross-faded: ``(F, 12·J)``."""
    F, T = new_hip.shape[0], manifold.window
    ramp = crossfade_ramp(T)
    starts = window_starts(F, T)
    # one batched pass of the decoder (as in window_latents): the feet solve's gradient traces, lowers and loads
    # one decoder, not one per window of the clip
    y = decode(manifold, mus, jnp.stack([new_hip[s : s + T] for s in starts])) * ramp[:, None]
    weight = np.zeros(F, np.float32)
    out = jnp.zeros((F, y.shape[-1]), y.dtype)
    for k, s in enumerate(starts):
        out = out.at[s : s + T].add(y[k])
        weight[s : s + T] += ramp
    return out / weight[:, None]


@partial(jax.jit, static_argnames=("solver", "max_steps", "smoothing", "start", "reach"))
def edit_contacts(manifold: ManifoldModel, fdelta: ContactModel, features, hip, target, lam=1e-3, sigma=1.0, *,
                  smoothing=3.0, start="shift", solver="lm", max_steps=1024, reach=0.95, path=None):
    """Reference-free contact editing (Eq. 6): a clip's features ``(F, 12·J)`` or ``(F, J, 12)`` and hip
    ``(F, 3)`` and a target pattern ``(F, 2)`` → ``(features (F, 12·J), ĥ (F, 3), predicted contacts (F, 2),
    EditReport)``; reconstruct with :func:`jaxcontact.decode_clip` along ĥ. ``path`` (default ``hip``) is the
    hip Eq. 6 edits, keeps the path of and starts from (:func:`paused_hip` for a removed step); the latents
    are always encoded with the clip's own ``hip``."""
    h_hat, report = edit_hip(fdelta, hip if path is None else path, target, lam, sigma, smoothing=smoothing,
                             start=start, solver=solver, max_steps=max_steps, reach=reach)
    return decode_along(manifold, features, hip, h_hat), h_hat, predict(fdelta, h_hat), report


def scale_speed(hip, s):
    """The hip's ground speed (v_x, v_z) scaled by ``s``, the turning rate ω_y kept."""
    hip = jnp.asarray(hip)
    return hip.at[..., :2].multiply(s)


PAUSE_KEEP = 0.1  # the share of the hip's speed kept where a removed step plants both feet
PAUSE_RAMP = 3.0  # frames (a Gaussian's σ) over which the hip slows into and out of a pause


def paused_hip(hip, pause, keep: float = PAUSE_KEEP, ramp: float = PAUSE_RAMP):
    """The hip slowed where ``pause (F,)`` is set (:func:`~jaxcontact.control.patterns.pause_frames`): its
    three channels (ground velocity and turning rate, so the route keeps its shape) scaled by a weight that
    falls smoothly to ``keep`` over ``ramp`` frames. A removed step's start: the walk stands while both feet
    are down and arrives later along the same route."""
    hip = jnp.asarray(hip)
    m = jnp.asarray(pause, hip.dtype)
    w = 1.0 - (1.0 - keep) * jnp.clip(gaussian_smooth(m, ramp, axis=0), 0.0, 1.0)
    return hip * w[:, None]


def replace_hip(hip, other):
    """Another motion's hip signal for a clip of ``len(hip)`` frames: the first frames of ``other`` (a clear
    error when it is shorter)."""
    F, G = np.shape(hip)[0], np.shape(other)[0]
    if G < F:
        raise ValueError(f"the other motion's hip has {G} frames, fewer than the clip's {F} (at 30 fps)")
    return jnp.asarray(other)[:F]


decode_along_jit = jax.jit(decode_along)  # compiled once per model and clip length
