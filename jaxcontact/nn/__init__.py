"""Networks: Flax linen modules with frozen-dataclass configurations (no training or data code)."""

from .contact_net import ContactNet, ContactNetConfig, hard_sigmoid, smooth_sigmoid, surrogate_bce
from .manifold import KL_REDUCTIONS, VARIANTS, Manifold, ManifoldConfig, kl_divergence, latent_shape, reparameterize
from .transformer import Block, Stack

__all__ = ["Block", "ContactNet", "ContactNetConfig", "KL_REDUCTIONS", "Manifold", "ManifoldConfig", "Stack",
           "VARIANTS", "hard_sigmoid", "kl_divergence", "latent_shape", "reparameterize", "smooth_sigmoid",
           "surrogate_bce"]
