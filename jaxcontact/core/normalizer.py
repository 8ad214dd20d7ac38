"""The one normalisation of the package: :class:`Normalizer`, a pytree of a mean and a standard deviation.

Every model keeps the statistics its network was trained on and turns physical arrays into the network's
(``normalize``: (x − mean) / std) and back (``denormalize``: x · std + mean) through this class, so that the
two directions are written once. Its leaves are arrays, so a model's normaliser traces under ``jit`` and
``grad`` like the model does."""

from __future__ import annotations

import dataclasses

import jax

__all__ = ["Normalizer"]


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Normalizer:
    """``mean`` and ``std`` broadcasting against the arrays they normalise (a model's ``(J, 12)`` feature
    statistics, say)."""

    mean: jax.Array
    std: jax.Array

    def normalize(self, x):
        """Physical → normalised: (x − mean) / std."""
        return (x - self.mean) / self.std

    def denormalize(self, x):
        """Normalised → physical: x · std + mean."""
        return x * self.std + self.mean
