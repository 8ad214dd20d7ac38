"""PyTorch twins of f_δ, the manifold and the style classifier, written as a torch user would write them.

The layouts follow the Flax modules exactly (see :mod:`jaxcontact.nn`), with torch's usual building blocks:
``nn.Conv1d`` with reflect padding for f_δ; ``nn.MultiheadAttention`` (one fused ``in_proj_weight``),
``nn.LayerNorm`` (ε = 1e-6, Flax's) and tanh-approximated GELU (Flax's ``nn.gelu``) for the post-norm
transformer blocks; MLD's U-Net skips. Tensors are batch-first: hip ``(B, T, 3)``, features ``(B, T, 12·J)``.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from ..nn.classifier import ClassifierConfig
from ..nn.contact_net import ContactNetConfig
from ..nn.manifold import ManifoldConfig

__all__ = ["ContactNet", "Block", "Stack", "Manifold", "StyleNet", "LAYER_NORM_EPS"]

LAYER_NORM_EPS = 1e-6  # Flax's LayerNorm default (torch's is 1e-5)


class ContactNet(nn.Module):
    """f_δ: ``(B, T, 3)`` normalised hip → ``(B, T, 2)`` logits (reflect-padded 'same' convolutions)."""

    def __init__(self, config: ContactNetConfig = ContactNetConfig()):
        super().__init__()
        self.config = config
        k, c = config.kernels, config.channels
        self.conv_in = nn.Conv1d(3, c, k[0])
        self.res = nn.ModuleList([nn.Conv1d(c, c, ki) for ki in k[1:-1]])
        self.conv_out = nn.Conv1d(c, config.outputs, k[-1])

    @staticmethod
    def _same(conv: nn.Conv1d, x):
        k = conv.kernel_size[0]
        pad = (k - 1) // 2
        if pad:
            x = F.pad(x, (pad, k - 1 - pad), mode="reflect")
        return conv(x)

    def forward(self, h):
        x = h.transpose(1, 2)  # (B, 3, T)
        x = F.relu(self._same(self.conv_in, x))
        for conv in self.res:
            x = x + F.relu(self._same(conv, x))
        return self._same(self.conv_out, x).transpose(1, 2)


class Block(nn.Module):
    """Post-norm block: self-attention, optional cross-attention to ``memory``, GELU FFN."""

    def __init__(self, cfg, cross: bool = False):
        super().__init__()
        w = cfg.width
        self.self_attn = nn.MultiheadAttention(w, cfg.heads, dropout=cfg.dropout, batch_first=True)
        self.norm_self = nn.LayerNorm(w, eps=LAYER_NORM_EPS)
        self.cross = cross
        if cross:
            self.cross_attn = nn.MultiheadAttention(w, cfg.heads, dropout=cfg.dropout, batch_first=True)
            self.norm_cross = nn.LayerNorm(w, eps=LAYER_NORM_EPS)
        self.ffn_in = nn.Linear(w, cfg.ffn)
        self.ffn_out = nn.Linear(cfg.ffn, w)
        self.norm_ffn = nn.LayerNorm(w, eps=LAYER_NORM_EPS)
        self.dropout = nn.Dropout(cfg.dropout)

    def forward(self, x, memory=None):
        a, _ = self.self_attn(x, x, x, need_weights=False)
        x = self.norm_self(x + self.dropout(a))
        if self.cross:
            a, _ = self.cross_attn(x, memory, memory, need_weights=False)
            x = self.norm_cross(x + self.dropout(a))
        f = self.ffn_out(self.dropout(F.gelu(self.ffn_in(x), approximate="tanh")))
        return self.norm_ffn(x + self.dropout(f))


class Stack(nn.Module):
    """``n`` blocks; with skip connections, MLD's U-Net (input blocks, a middle one, output blocks that
    first concatenate the matching input's activation and project it back)."""

    def __init__(self, cfg, n: int, cross: bool = False):
        super().__init__()
        self.unet = cfg.skip_connections and n >= 3
        if not self.unet:
            self.blocks = nn.ModuleList([Block(cfg, cross) for _ in range(n)])
            return
        half = (n - 1) // 2
        self.inputs = nn.ModuleList([Block(cfg, cross) for _ in range(half)])
        self.middle = Block(cfg, cross)
        self.skips = nn.ModuleList([nn.Linear(2 * cfg.width, cfg.width) for _ in range(half)])
        self.outputs = nn.ModuleList([Block(cfg, cross) for _ in range(half)])
        self.extra = nn.ModuleList([Block(cfg, cross) for _ in range(n - 2 * half - 1)])

    def forward(self, x, memory=None):
        if not self.unet:
            for b in self.blocks:
                x = b(x, memory)
            return x
        saved = []
        for b in self.inputs:
            x = b(x, memory)
            saved.append(x)
        x = self.middle(x, memory)
        for skip, b in zip(self.skips, self.outputs):
            x = b(skip(torch.cat([x, saved.pop()], dim=-1)), memory)
        for b in self.extra:
            x = b(x, memory)
        return x


class Manifold(nn.Module):
    """The CVAE manifold (all three variants): ``encode(x, h) -> (mu, logvar)``, ``decode(z, h) -> x`` on
    normalised tensors; ``forward(x, h)`` decodes the posterior mean."""

    def __init__(self, cfg: ManifoldConfig, features: int):
        super().__init__()
        self.cfg = cfg
        w = cfg.width
        self.pos_embedding = nn.Parameter(torch.zeros(cfg.max_frames, w))
        self.embed = nn.Linear(features + (3 if cfg.encoder_uses_hip else 0), w)
        self.encoder = Stack(cfg, cfg.encoder_layers)
        if cfg.variant == "frame":
            self.frame_head = nn.Linear(w, 2 * cfg.frame_latent)
            self.phases = nn.Parameter(torch.zeros(cfg.phases, w))
            self.query = nn.Linear(cfg.frame_latent + 3, w)
        else:
            self.dist_tokens = nn.Parameter(torch.zeros(2 * cfg.latent_tokens, w))
            self.latent_pos = nn.Parameter(torch.zeros(cfg.latent_tokens, w))
            if cfg.variant != "nohip":
                self.query = nn.Linear(3, w)
        self.decoder = Stack(cfg, cfg.decoder_layers, cross=True)
        self.out = nn.Linear(w, features)

    def _check_len(self, T):
        if T > self.cfg.max_frames:
            raise ValueError(f"{T} frames exceed the positional embedding's {self.cfg.max_frames}")

    def encode(self, x, h=None):
        c = self.cfg
        B, T, _ = x.shape
        self._check_len(T)
        inp = torch.cat([x, h], dim=-1) if c.encoder_uses_hip else x
        e = self.embed(inp) + self.pos_embedding[:T]
        if c.variant == "frame":
            stats = self.frame_head(self.encoder(e))
            return stats[..., : c.frame_latent], stats[..., c.frame_latent :]
        L = c.latent_tokens
        tok = self.dist_tokens.expand(B, -1, -1)
        o = self.encoder(torch.cat([tok, e], dim=1))
        return o[:, :L], o[:, L : 2 * L]

    def decode(self, z, h):
        c = self.cfg
        B, T, _ = h.shape
        self._check_len(T)
        pos = self.pos_embedding[:T].expand(B, -1, -1)
        if c.variant == "frame":
            q = self.query(torch.cat([z, h], dim=-1)) + pos
            memory = self.phases.expand(B, -1, -1)
        else:
            q = pos if c.variant == "nohip" else self.query(h) + pos
            memory = z + self.latent_pos
        return self.out(self.decoder(q, memory))

    def forward(self, x, h):
        mu, _ = self.encode(x, h)
        return self.decode(mu, h)


class StyleNet(nn.Module):
    """The style classifier's network: ``(B, T, J·12)`` (hip hidden, normalised:
    :func:`jaxcontact.classifier.model.classifier_input`) → class logits ``(B, classes)``, or with
    ``embed_only`` the embedding style FMD compares ``(B, embedding)``. Three blocks of [reflect-padded
    convolution, LeakyReLU(0.2), average pooling by 2], the mean over time, a linear layer, LeakyReLU, dropout,
    the logits."""

    def __init__(self, cfg: ClassifierConfig, features: int):
        super().__init__()
        self.cfg = cfg
        prev = features
        for i, ch in enumerate(cfg.channels):
            setattr(self, f"conv_{i}", nn.Conv1d(prev, ch, cfg.kernel))
            prev = ch
        self.embedding = nn.Linear(prev, cfg.embedding)
        self.dropout = nn.Dropout(cfg.dropout)
        self.logits = nn.Linear(cfg.embedding, cfg.classes)

    def forward(self, x, embed_only: bool = False):
        k = self.cfg.kernel
        h = x.transpose(1, 2)  # (B, C, T)
        for i in range(len(self.cfg.channels)):
            h = F.pad(h, ((k - 1) // 2, k - 1 - (k - 1) // 2), mode="reflect")
            h = F.leaky_relu(getattr(self, f"conv_{i}")(h), 0.2)
            T2 = h.shape[-1] // 2
            h = h[..., : 2 * T2].reshape(h.shape[0], h.shape[1], T2, 2).mean(dim=-1)
        e = self.embedding(h.mean(dim=-1))
        if embed_only:
            return e
        return self.logits(self.dropout(F.leaky_relu(e, 0.2)))
