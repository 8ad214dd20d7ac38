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
import json
from pathlib import Path

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["ContactNetConfig", "ContactNet", "hard_sigmoid", "surrogate_bce", "ContactModel"]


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


def surrogate_bce(logits, labels):
    """Binary cross-entropy on the logistic surrogate of the hard sigmoid, σ(2x/3): the same 0.5
    decision boundary and slope at 0, with a gradient everywhere (the hard sigmoid's is zero once
    saturated, which would freeze confidently wrong frames)."""
    z = logits * (2.0 / 3.0)
    return jnp.maximum(z, 0) - z * labels + jnp.log1p(jnp.exp(-jnp.abs(z)))


@dataclasses.dataclass(frozen=True)
class ContactModel:
    """A trained f_δ: configuration, parameters and the hip std it normalises by.

    ``predict(hip)`` maps raw (unnormalised) hip signals ``(..., T, 3)`` to probabilities; it is a pure
    jnp function of its input, so ``jax.grad`` flows through it (Eq. 6)."""

    config: ContactNetConfig
    params: dict
    hip_std: np.ndarray
    info: dict = dataclasses.field(default_factory=dict)

    def logits(self, hip):
        return ContactNet(self.config).apply({"params": self.params}, jnp.asarray(hip) / jnp.asarray(self.hip_std))

    def predict(self, hip):
        return hard_sigmoid(self.logits(hip))

    def contacts(self, hip):
        """Binary contacts (probability > 0.5, i.e. logit > 0)."""
        return np.asarray(self.logits(hip)) > 0

    # ---------------------------------------------------------------- bundling
    def save(self, path) -> None:
        """Write ``path`` (.msgpack parameters) and ``path.json`` (config, hip std, info), atomically."""
        from flax import serialization

        from ..bvh import _atomic_write

        path = Path(path)
        _atomic_write(path, serialization.to_bytes(jax.device_get(self.params)))
        meta = {"config": dataclasses.asdict(self.config), "hip_std": np.asarray(self.hip_std).tolist(), "info": self.info}
        _atomic_write(path.with_suffix(".json"), json.dumps(meta, indent=2).encode())

    @classmethod
    def load(cls, path) -> "ContactModel":
        from flax import serialization

        path = Path(path)
        meta = json.loads(path.with_suffix(".json").read_text())
        cfg = ContactNetConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in meta["config"].items()})
        template = ContactNet(cfg).init(jax.random.PRNGKey(0), jnp.zeros((1, 16, 3)))["params"]
        params = serialization.from_bytes(template, path.read_bytes())
        return cls(cfg, params, np.asarray(meta["hip_std"], np.float32), meta.get("info", {}))
