"""The CVAE motion manifold (main paper §3.2, supplement §1.2.2 and §2.1), Flax linen.

* **Encoder** (after MLD): a per-frame linear embedding of the normalised 12·J features, learnable
  distribution tokens (``latent_tokens`` for μ and as many for log σ²) prepended, a learned global
  positional embedding, transformer layers (post-norm, GELU) with MLD's U-Net skip connections, and μ,
  log σ² read from the token outputs: z ∈ R^{latent_tokens × width}.
* **Decoder**: the hip signal, linearly embedded to the width plus the global positional embedding, is
  the query of every block (self-attention over frames, cross-attention to z, FFN); a final linear
  layer gives the motion features.

Variants (``ManifoldConfig.variant``):

* ``sequence``: the paper's manifold (above).
* ``frame``: the frame-level ablation (supplement §2.1): the encoder keeps the time axis and gives
  ``frame_latent`` coefficients per frame; the decoder's query is ``[z_t, h_t]`` embedded, and its keys and
  values are ``phases`` learned "motion phase" vectors.
* ``nohip``: MLD, no hip condition: the decoder's query is the positional embedding alone.

Every ASSUMED detail of the spec is a field of :class:`ManifoldConfig` with the spec's default.
"""

from __future__ import annotations

import dataclasses

import flax.linen as nn
import jax
import jax.numpy as jnp

from .transformer import Stack

__all__ = ["ManifoldConfig", "Manifold", "VARIANTS", "KL_REDUCTIONS", "kl_divergence", "latent_shape", "reparameterize"]

VARIANTS = ("sequence", "frame", "nohip")
# how the KL term is reduced before β multiplies it: "mean" over the batch and every latent element
# (MLD's convention), or "sum" over one example's latent elements, then the mean over the batch
KL_REDUCTIONS = ("mean", "sum")


@dataclasses.dataclass(frozen=True)
class ManifoldConfig:
    """Architecture and loss settings.

    The defaults are the paper's (``paper``): 9 + 9 layers of width 256, 4 heads, FFN 1024, GELU,
    dropout 0.1, post-norm, U-Net skips, z of 8 × 256, β = 1e-4 (MLD's λ_KL, ASSUMED) on the KL averaged
    over latent elements (``kl_reduction="mean"``, MLD's convention), smooth-L1
    reconstruction on normalised features (ASSUMED), the encoder without the hip as input (ASSUMED).
    """

    variant: str = "sequence"
    width: int = 256
    encoder_layers: int = 9
    decoder_layers: int = 9
    heads: int = 4
    ffn: int = 1024
    dropout: float = 0.1
    latent_tokens: int = 8
    frame_latent: int = 8
    phases: int = 8
    max_frames: int = 256
    skip_connections: bool = True
    encoder_uses_hip: bool = False
    beta: float = 1e-4
    kl_reduction: str = "mean"
    smooth_l1_delta: float = 1.0
    # weight of the integrated-velocity term (not in the paper, 0 there): the smooth-L1 of the drift that
    # velocity-based reconstruction of the decoded features would accumulate against the data's own, in
    # units of each joint's position std (see ``jaxcontact.manifold.losses.integrated_velocity_error``)
    velocity_integral_weight: float = 0.0
    # weight of the foot-contact term (not in the paper, 0 there; MDM's foot-contact loss on the decoded
    # velocities): the mean squared normalised velocity of each foot joint at the frames where the data's
    # same joint moves less than the contact rule's ε_v (see ``jaxcontact.manifold.losses.foot_contact_error``)
    foot_contact_weight: float = 0.0
    # share of each training batch decoded from z ~ N(0, I) instead of the posterior (not in the paper, 0
    # there): those rows, which are what sampling produces, get no reconstruction or KL term, only the
    # drift of their own decoded velocities against their own decoded positions (velocity_integral_weight,
    # see ``jaxcontact.manifold.losses.velocity_self_drift``) and the foot-contact term against the data of their hip's
    # window (foot_contact_weight)
    prior_fraction: float = 0.0

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        if self.kl_reduction not in KL_REDUCTIONS:
            raise ValueError(f"kl_reduction must be one of {KL_REDUCTIONS}, got {self.kl_reduction!r}")
        if self.velocity_integral_weight < 0 or self.foot_contact_weight < 0:
            raise ValueError("velocity_integral_weight and foot_contact_weight must be >= 0, got "
                             f"{self.velocity_integral_weight}, {self.foot_contact_weight}")
        if not 0.0 <= self.prior_fraction < 1.0:
            raise ValueError(f"prior_fraction must be in [0, 1), got {self.prior_fraction}")
        if self.width % self.heads:
            raise ValueError(f"width {self.width} is not divisible by {self.heads} heads")


def reparameterize(rng, mu, logvar):
    """z = μ + σ·ε with ε ~ N(0, I) drawn from ``rng`` (σ = exp(½ log σ²))."""
    return mu + jnp.exp(0.5 * logvar) * jax.random.normal(rng, mu.shape, mu.dtype)


def kl_divergence(mu, logvar):
    """KL(N(μ, σ²) ‖ N(0, I)) per element, ½ (μ² + σ² − 1 − log σ²); callers reduce."""
    return 0.5 * (mu**2 + jnp.exp(logvar) - 1.0 - logvar)


class Manifold(nn.Module):
    """``encode(x, h) -> (mu, logvar)``, ``decode(z, h) -> x``; ``__call__`` does both (training).

    Shapes: x ``(B, T, D)`` normalised features (D = 12·J), h ``(B, T, 3)`` normalised hip;
    z ``(B, latent_tokens, width)`` (``sequence``/``nohip``) or ``(B, T, frame_latent)`` (``frame``).
    """

    cfg: ManifoldConfig
    features: int

    def setup(self):
        c = self.cfg
        self.pos = self.param("pos_embedding", nn.initializers.normal(0.02), (c.max_frames, c.width))
        self.embed = nn.Dense(c.width, name="embed")
        self.encoder = Stack(c, c.encoder_layers, cross=False, name="encoder")
        if c.variant == "frame":
            self.head = nn.Dense(2 * c.frame_latent, name="frame_head")
            self.phase_kv = self.param("phases", nn.initializers.normal(0.02), (c.phases, c.width))
        else:
            self.tokens = self.param("dist_tokens", nn.initializers.normal(0.02), (2 * c.latent_tokens, c.width))
            self.latent_pos = self.param("latent_pos", nn.initializers.normal(0.02), (c.latent_tokens, c.width))
        if c.variant != "nohip":
            self.query = nn.Dense(c.width, name="query")
        self.decoder = Stack(c, c.decoder_layers, cross=True, name="decoder")
        self.out = nn.Dense(self.features, name="out")

    def _check_len(self, T):
        if T > self.cfg.max_frames:
            raise ValueError(f"{T} frames exceed the positional embedding's {self.cfg.max_frames}")

    def encode(self, x, h=None, *, deterministic=True):
        c = self.cfg
        B, T, _ = x.shape
        self._check_len(T)
        inp = jnp.concatenate([x, h], axis=-1) if c.encoder_uses_hip else x
        e = self.embed(inp) + self.pos[:T]
        if c.variant == "frame":
            o = self.encoder(e, deterministic=deterministic)
            stats = self.head(o)
            return stats[..., : c.frame_latent], stats[..., c.frame_latent :]
        L = c.latent_tokens
        tok = jnp.broadcast_to(self.tokens, (B,) + self.tokens.shape)
        o = self.encoder(jnp.concatenate([tok, e], axis=1), deterministic=deterministic)
        return o[:, :L], o[:, L : 2 * L]

    def decode(self, z, h, *, deterministic=True):
        c = self.cfg
        B, T, _ = h.shape
        self._check_len(T)
        pos = jnp.broadcast_to(self.pos[:T], (B, T, c.width))
        if c.variant == "frame":
            q = self.query(jnp.concatenate([z, h], axis=-1)) + pos
            memory = jnp.broadcast_to(self.phase_kv, (B,) + self.phase_kv.shape)
        else:
            q = pos if c.variant == "nohip" else self.query(h) + pos
            memory = z + self.latent_pos
        return self.out(self.decoder(q, memory, deterministic=deterministic))

    def __call__(self, x, h, rng=None, *, deterministic=True):
        mu, logvar = self.encode(x, h, deterministic=deterministic)
        z = mu if rng is None else reparameterize(rng, mu, logvar)
        return self.decode(z, h, deterministic=deterministic), mu, logvar

    def latent_shape(self, T):
        return latent_shape(self.cfg, T)


def latent_shape(cfg: ManifoldConfig, frames: int) -> tuple[int, int]:
    """The shape of one window's latent z: ``(frames, frame_latent)`` for the frame-level variant,
    ``(latent_tokens, width)`` otherwise."""
    return (frames, cfg.frame_latent) if cfg.variant == "frame" else (cfg.latent_tokens, cfg.width)
