"""f_δ: hip velocity → foot contacts (supplement §1.2.1).

Five 1-D convolutions of 32 channels with temporal kernels 11, 5, 5, 5, 1; the middle three are
residual (``x + ReLU(conv(x))``); ReLU in the hidden layers and a HardSigmoid at the output
(PyTorch's ``clamp(x/6 + 1/2, 0, 1)``). Convolutions are stride 1 with "same" reflect padding, no
normalisation. The input is h = (v_x, v_z, ω_y) divided by the dataset's hip std (no mean shift, so
scaling the hip is a pure scaling of the input); the output is one contact probability per leg.

Parameter names (``conv_in``, ``res_0..2``, ``conv_out``, each with ``kernel (k, C_in, C_out)`` and
``bias``) map one to one onto a PyTorch ``Conv1d`` stack (weight ``(C_out, C_in, k)``).
"""

from __future__ import annotations

import dataclasses

import flax.linen as nn
import jax
import jax.numpy as jnp

__all__ = ["ContactNetConfig", "ContactNet", "hard_sigmoid", "smooth_sigmoid", "surrogate_bce"]


@dataclasses.dataclass(frozen=True)
class ContactNetConfig:
    channels: int = 32
    kernels: tuple[int, ...] = (11, 5, 5, 5, 1)
    outputs: int = 2


def hard_sigmoid(x):
    """PyTorch's HardSigmoid: clamp(x / 6 + 1/2, 0, 1)."""
    return jnp.clip(x / 6.0 + 0.5, 0.0, 1.0)


class ContactNet(nn.Module):
    """``(..., T, 3)`` normalised hip signal → ``(..., T, 2)`` pre-activations (logits)."""

    config: ContactNetConfig = ContactNetConfig()

    def _conv(self, x, features, k, name):
        pad = (k - 1) // 2
        if pad:
            widths = [(0, 0)] * (x.ndim - 2) + [(pad, k - 1 - pad), (0, 0)]
            x = jnp.pad(x, widths, mode="reflect")
        return nn.Conv(features, (k,), padding="VALID", name=name)(x)

    @nn.compact
    def __call__(self, h):
        c = self.config
        lead = h.shape[:-2]
        x = h.reshape((-1,) + h.shape[-2:])
        k = c.kernels
        x = nn.relu(self._conv(x, c.channels, k[0], "conv_in"))
        for i, ki in enumerate(k[1:-1]):
            x = x + nn.relu(self._conv(x, c.channels, ki, f"res_{i}"))
        x = self._conv(x, c.outputs, k[-1], "conv_out")
        return x.reshape(lead + x.shape[-2:])


# the logistic surrogate of the hard sigmoid: σ(2x/3) has the same value (1/2) and slope (1/6) at 0
SURROGATE_SLOPE = 2.0 / 3.0


def smooth_sigmoid(x):
    """σ(2x/3): the smooth surrogate of :func:`hard_sigmoid` that f_δ is trained through (same 0.5
    crossing and slope at 0, non-zero gradient everywhere)."""
    return jax.nn.sigmoid(x * SURROGATE_SLOPE)


def surrogate_bce(logits, labels):
    """Binary cross-entropy on the logistic surrogate of the hard sigmoid, σ(2x/3): the same 0.5
    decision boundary and slope at 0, with a gradient everywhere (the hard sigmoid's is zero once
    saturated, which would freeze confidently wrong frames)."""
    z = logits * SURROGATE_SLOPE
    return jnp.maximum(z, 0) - z * labels + jnp.log1p(jnp.exp(-jnp.abs(z)))
