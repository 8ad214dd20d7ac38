"""The f_δ configurations, in one registry: :data:`CONFIGS` maps a name to a :class:`ContactTrainConfig`
(network, optimisation, data).

* ``paper``: the supplement's network and AdamW (lr 1e-4, weight decay 1e-2), 20,000 steps of 256
  windows; the bundled model was trained with it (``experiments/fdelta.py``).
* ``tiny``: 8 channels, a few steps on 32-frame windows, for tests.
"""

from __future__ import annotations

import dataclasses

from ..datasets import DatasetConfig
from ..nn.contact_net import ContactNetConfig
from ..core.train_config import TrainConfig

__all__ = ["ContactTrainConfig", "CONFIGS"]


@dataclasses.dataclass(frozen=True)
class ContactTrainConfig:
    """f_δ training: network, optimisation and data; random hip scaling in ``scale_range`` on a
    ``scale_prob`` share of the windows (the evaluation's scaled test uses the same range)."""

    train: TrainConfig = TrainConfig(steps=20000, batch_size=256, learning_rate=1e-4, weight_decay=1e-2,
                                     checkpoint_every=1000, log_every=100)
    model: ContactNetConfig = ContactNetConfig()
    data: DatasetConfig = DatasetConfig()
    scale_range: tuple[float, float] = (0.5, 1.5)
    scale_prob: float = 0.5


CONFIGS = {
    "paper": ContactTrainConfig(),
    "tiny": ContactTrainConfig(
        train=TrainConfig(steps=10, batch_size=8, learning_rate=1e-3, weight_decay=1e-2, checkpoint_every=5,
                          log_every=1, keep_checkpoints=2),
        model=ContactNetConfig(channels=8),
        data=DatasetConfig(window=32, stride=16),
    ),
}
