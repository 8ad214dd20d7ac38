"""The hip dials' shared array maths (jaxcontact.transfer.hip_parts) against numpy in float64, in both
namespaces it serves (jax.numpy and torch)."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxcontact.core.rules import InferenceRules
from jaxcontact.transfer import hip_parts as hp

pytestmark = pytest.mark.usefixtures("x64")  # float64 on the JAX side, against numpy's float64


def _namespaces():
    out = [("jax", lambda a: jnp.asarray(a), np.asarray)]
    try:
        import torch

        out.append(("torch", lambda a: torch.as_tensor(np.asarray(a)), lambda t: t.numpy()))
    except ImportError:  # the twin is optional
        pass
    return out


@pytest.mark.parametrize("name,to,back", _namespaces(), ids=lambda v: v if isinstance(v, str) else "")
def test_interp_is_numpys_row_by_row_clamped_and_flat_steps_included(name, to, back):
    rng = np.random.default_rng(3)
    xs = np.cumsum(rng.uniform(0.0, 1.0, size=(4, 20)), axis=-1)
    xs[:, 5] = xs[:, 4]  # a flat step: numpy takes the left value there
    fs = rng.normal(size=(4, 20, 3))
    x = rng.uniform(xs[:, :1] - 2, xs[:, -1:] + 2, size=(4, 30))  # beyond both ends too
    x[:, 0] = xs[:, 4]
    got = back(hp.interp(to(x), to(xs), to(fs)))
    want = np.stack([np.stack([np.interp(x[b], xs[b], fs[b, :, c]) for c in range(3)], -1) for b in range(4)])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    got1 = back(hp.interp(to(x), to(xs), to(fs[..., 0])))
    np.testing.assert_allclose(got1, want[..., 0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name,to,back", _namespaces(), ids=lambda v: v if isinstance(v, str) else "")
def test_slow_part_is_a_mirrored_moving_average(name, to, back):
    rng = np.random.default_rng(4)
    h = rng.normal(size=(2, 40, 3))
    n, p = 7, 3
    mirrored = np.concatenate([h[:, 1:p + 1][:, ::-1], h, h[:, -p - 1:-1][:, ::-1]], axis=1)
    want = np.stack([mirrored[:, t:t + n].mean(1) for t in range(40)], 1)
    np.testing.assert_allclose(back(hp.slow_part(to(h), n)), want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name,to,back", _namespaces(), ids=lambda v: v if isinstance(v, str) else "")
def test_gait_phase_finds_a_sinusoids_frequency_and_phase(name, to, back):
    T = 64
    omega = hp.sinusoid_fits(T)[0][97]  # one of the candidate frequencies, exactly
    tau = np.arange(T) - (T - 1) / 2
    theta = 0.7
    sig = 0.6 * np.cos(omega * tau - theta)
    prob = np.stack([0.5 + sig / 2, 0.5 - sig / 2], -1)[None]  # left − right = sig
    phase, amp = (back(a) for a in hp.gait_phase(to(prob)))
    np.testing.assert_allclose(amp, [0.6], atol=1e-9)
    np.testing.assert_allclose(phase[0], omega * tau - theta, atol=1e-9)


@pytest.mark.parametrize("name,to,back", _namespaces(), ids=lambda v: v if isinstance(v, str) else "")
def test_retime_reads_a_signal_at_the_target_phase(name, to, back):
    T = 48
    phase = np.linspace(0.0, 3 * np.pi, T)[None]  # 1.5 cycles
    signal = np.stack([np.sin(phase[0]), np.cos(phase[0])], -1)[None]
    target = phase + 0.4 + 2 * np.pi  # a whole cycle ahead: moved back into the range first
    got = back(hp.retime(to(signal), to(phase), to(target)))
    inside = (phase[0] + 0.4) <= phase[0, -1]
    want = np.stack([np.sin(phase[0] + 0.4), np.cos(phase[0] + 0.4)], -1)
    # linear interpolation between frames 0.2 rad apart: within 0.2² / 8 of the sinusoid
    np.testing.assert_allclose(got[0][inside], want[inside], atol=(3 * np.pi / (T - 1)) ** 2 / 8 + 1e-12)


def test_the_papers_dials_leave_the_generators_hip_as_it_is():
    rng = np.random.default_rng(5)
    H0, hc, hs, hk, ht = (jnp.asarray(rng.normal(size=(2, 64, 3))) for _ in range(5))
    H, _ = hp.dialled_hip(H0, hc, hs, hk, ht, InferenceRules.paper(), style_weight=1.0, contact_weight=1.0,
                          trajectory_weight=1.0)
    np.testing.assert_array_equal(np.asarray(H), np.asarray(H0))
    with pytest.raises(ValueError, match="pass probability"):
        hp.dialled_hip(H0, hc, hs, hk, ht, InferenceRules(contact_dial="timing"), style_weight=1.0, contact_weight=1.0,
                       trajectory_weight=0.0)
    # the anchored path at weight 0: the content's slow part under H₀'s gait
    H, _ = hp.dialled_hip(H0, hc, hs, hk, ht, InferenceRules(trajectory_dial="anchored", slow_frames=7),
                          style_weight=1.0, contact_weight=0.0, trajectory_weight=0.0)
    np.testing.assert_allclose(np.asarray(H), np.asarray(H0 - hp.slow_part(H0, 7) + hp.slow_part(hc, 7)), atol=1e-12)


@pytest.mark.parametrize("name,to,back", _namespaces(), ids=lambda v: v if isinstance(v, str) else "")
def test_timing_dial_re_times_only_where_the_content_walks_too(name, to, back):
    """``in_step(..., prob_content=...)``: window 0's content alternates (a 0.6-amplitude sinusoid over more than a
    cycle), window 1's stands (both feet down throughout); both generator hips and contact hips walk. Window 1 keeps
    the ``"gait"`` rule's change, given, exactly; window 0 gets the re-timed blend, as without the content's test."""
    T = 64
    fits = hp.sinusoid_fits(T)
    tau = np.arange(T) - (T - 1) / 2
    walk = lambda w, th: np.stack([0.5 + 0.3 * np.cos(w * tau - th), 0.5 - 0.3 * np.cos(w * tau - th)], -1)  # noqa: E731
    prob0 = np.stack([walk(fits[0][120], 0.2), walk(fits[0][120], 0.2)])
    probk = np.stack([walk(fits[0][90], 1.0), walk(fits[0][90], 1.0)])
    content = np.stack([walk(fits[0][120], 0.2), np.ones((T, 2))])
    rng = np.random.default_rng(6)
    fast0, fastk, gait_change = (rng.normal(size=(2, T, 3)) for _ in range(3))
    args = [to(a) for a in (prob0, probk, fast0, fastk)]
    free, ok_free = (back(a) for a in hp.in_step(*args, 0.7, to(gait_change)))
    got, ok = (back(a) for a in hp.in_step(*args, 0.7, to(gait_change), prob_content=to(content)))
    assert list(ok_free) == [True, True] and list(ok) == [True, False]
    np.testing.assert_array_equal(got[1], gait_change[1])
    np.testing.assert_array_equal(got[0], free[0])
    assert not np.allclose(free[1], gait_change[1])
