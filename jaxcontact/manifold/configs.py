"""The manifold configurations, in one registry: :data:`CONFIGS` maps a name to a
:class:`ManifoldTrainConfig` (network, optimisation, data, validation split).

* ``paper``: the paper's network (9 + 9 layers of width 256, z of 8 × 256, β 1e-4 on the mean KL; see
  :class:`~jaxcontact.nn.manifold.ManifoldConfig`) and AdamW lr 1e-4, weight decay 1e-2, batch 128
  (MLD's VAE default, ASSUMED), 100,000 steps.
* ``cpu``: reduced to train on a 2-core CPU within an hour: width 128, 3 + 3 layers, FFN 512, z of 4 × 128,
  no dropout, β 0.1 on the mean KL, AdamW lr 1e-3 with 300 warm-up steps and clipping at 1, batch 32,
  windows at random offsets, 10 % of the training takes held out for validation, and two loss terms that
  are not in the paper (integrated velocity 0.02, foot contact 0.5). Each reduction and term was chosen
  by a recorded run: see ``experiments/README.md`` (study ``manifold``) for the runs and their numbers.
* ``tiny``: a few steps on 32-frame windows, for tests.
"""

from __future__ import annotations

import dataclasses

from ..datasets import DatasetConfig
from ..nn.manifold import ManifoldConfig
from ..core.train_config import TrainConfig

__all__ = ["ManifoldTrainConfig", "CONFIGS"]


@dataclasses.dataclass(frozen=True)
class ManifoldTrainConfig:
    """``random_offsets``: train on windows starting at any frame of the training clips (about 27×
    more distinct windows than the stride grid on Bandai), not only on the dataset's window table.
    ``validation_fraction``: hold this fraction of the training takes out of training as a ``val``
    split (:meth:`WindowDataset.with_validation` with ``validation_seed``), for choices made after
    training (a checkpoint, a reconstruction setting) without touching the test takes."""

    model: ManifoldConfig
    train: TrainConfig
    data: DatasetConfig = DatasetConfig()
    random_offsets: bool = True
    validation_fraction: float = 0.0
    validation_seed: int = 1


CONFIGS = {
    "paper": ManifoldTrainConfig(
        ManifoldConfig(),
        TrainConfig(steps=100000, batch_size=128, learning_rate=1e-4, weight_decay=1e-2, checkpoint_every=1000,
                    log_every=100)),
    "cpu": ManifoldTrainConfig(
        ManifoldConfig(width=128, encoder_layers=3, decoder_layers=3, ffn=512, latent_tokens=4, beta=0.1,
                       dropout=0.0, velocity_integral_weight=0.02, foot_contact_weight=0.5),
        TrainConfig(steps=10000, batch_size=32, learning_rate=1e-3, weight_decay=1e-2, warmup_steps=300,
                    clip_norm=1.0, checkpoint_every=500, log_every=50),
        validation_fraction=0.1),
    "tiny": ManifoldTrainConfig(
        ManifoldConfig(width=32, encoder_layers=1, decoder_layers=1, heads=2, ffn=64, latent_tokens=2,
                       frame_latent=4, phases=4, max_frames=64, dropout=0.0),
        TrainConfig(steps=50, batch_size=8, learning_rate=1e-3, weight_decay=1e-2, warmup_steps=0, clip_norm=1.0,
                    checkpoint_every=25, log_every=5),
        DatasetConfig(window=32, stride=16)),
}
