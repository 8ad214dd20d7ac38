"""Transformer blocks shared by the networks (post-norm, GELU), after MLD's VAE."""

from __future__ import annotations

from typing import Any

import flax.linen as nn
import jax.numpy as jnp

__all__ = ["Block", "Stack"]


class Block(nn.Module):
    """Post-norm transformer block: self-attention, optional cross-attention to ``memory``, FFN.

    ``cfg`` needs ``heads``, ``width``, ``ffn`` and ``dropout``."""

    cfg: Any
    cross: bool = False

    @nn.compact
    def __call__(self, x, memory=None, *, deterministic=True):
        c = self.cfg
        drop = nn.Dropout(c.dropout, deterministic=deterministic)
        a = nn.MultiHeadDotProductAttention(c.heads, dropout_rate=c.dropout, deterministic=deterministic,
                                            name="self_attn")(x, x)
        x = nn.LayerNorm(name="norm_self")(x + drop(a))
        if self.cross:
            a = nn.MultiHeadDotProductAttention(c.heads, dropout_rate=c.dropout, deterministic=deterministic,
                                                name="cross_attn")(x, memory)
            x = nn.LayerNorm(name="norm_cross")(x + drop(a))
        f = nn.Dense(c.ffn, name="ffn_in")(x)
        f = nn.Dense(c.width, name="ffn_out")(drop(nn.gelu(f)))
        return nn.LayerNorm(name="norm_ffn")(x + drop(f))


class Stack(nn.Module):
    """``n`` blocks; with ``cfg.skip_connections``, MLD's U-Net: n//2 input blocks, a middle one, n//2
    output blocks that first concatenate the matching input block's activation and project it back
    (Linear 2w → w)."""

    cfg: Any
    n: int
    cross: bool = False

    @nn.compact
    def __call__(self, x, memory=None, *, deterministic=True):
        c = self.cfg
        if not c.skip_connections or self.n < 3:
            for i in range(self.n):
                x = Block(c, self.cross, name=f"block_{i}")(x, memory, deterministic=deterministic)
            return x
        half = (self.n - 1) // 2
        saved = []
        for i in range(half):
            x = Block(c, self.cross, name=f"in_{i}")(x, memory, deterministic=deterministic)
            saved.append(x)
        x = Block(c, self.cross, name="middle")(x, memory, deterministic=deterministic)
        for i in range(half):
            x = nn.Dense(c.width, name=f"skip_{i}")(jnp.concatenate([x, saved.pop()], axis=-1))
            x = Block(c, self.cross, name=f"out_{i}")(x, memory, deterministic=deterministic)
        for i in range(self.n - 2 * half - 1):  # even n: one extra block at the end
            x = Block(c, self.cross, name=f"extra_{i}")(x, memory, deterministic=deterministic)
        return x
