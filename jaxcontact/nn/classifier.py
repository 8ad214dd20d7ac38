"""The style classifier for the paper's style metrics (SA, style FMD): a temporal CNN over the 12·J
features with the root motion removed (:func:`jaxcontact.transfer.hide_root`), so it judges the body's
motion and not the path or speed of the hip.

``(B, T, J·12)`` → three blocks of [kernel-k convolution, LeakyReLU(0.2), average pooling by 2] → the
mean over time → a linear layer (the ``embedding``, the features style FMD compares) → LeakyReLU →
dropout → the class logits."""

from __future__ import annotations

import dataclasses

import flax.linen as nn
import jax.numpy as jnp

__all__ = ["ClassifierConfig", "StyleNet"]


@dataclasses.dataclass(frozen=True)
class ClassifierConfig:
    channels: tuple[int, ...] = (128, 128, 256)
    kernel: int = 5
    embedding: int = 128
    dropout: float = 0.2
    classes: int = 7

    def __post_init__(self):
        object.__setattr__(self, "channels", tuple(int(c) for c in self.channels))


class StyleNet(nn.Module):
    cfg: ClassifierConfig

    @nn.compact
    def __call__(self, x, *, deterministic=True, embed_only=False):
        c = self.cfg
        h = x
        for i, ch in enumerate(c.channels):
            pad = (c.kernel - 1) // 2
            h = jnp.pad(h, [(0, 0), (pad, c.kernel - 1 - pad), (0, 0)], mode="reflect")
            h = nn.leaky_relu(nn.Conv(ch, (c.kernel,), padding="VALID", name=f"conv_{i}")(h), 0.2)
            T2 = h.shape[1] // 2
            h = h[:, : 2 * T2].reshape(h.shape[0], T2, 2, ch).mean(axis=2)
        e = nn.Dense(c.embedding, name="embedding")(jnp.mean(h, axis=1))
        if embed_only:
            return e
        e = nn.Dropout(c.dropout, deterministic=deterministic)(nn.leaky_relu(e, 0.2))
        return nn.Dense(c.classes, name="logits")(e)
