"""The style classifier's training configurations (named presets)."""

from __future__ import annotations

import dataclasses

from ..core.train_config import TrainConfig
from ..nn.classifier import ClassifierConfig

__all__ = ["ClassifierTrainConfig", "CONFIGS"]


@dataclasses.dataclass(frozen=True)
class ClassifierTrainConfig:
    """``styles_from``: only clips whose take starts with this prefix (Bandai dataset 2: seven styles);
    ``validation_fraction`` / ``validation_seed``: the validation takes (the manifold's)."""

    model: ClassifierConfig = ClassifierConfig()
    train: TrainConfig = TrainConfig(steps=3000, batch_size=64, learning_rate=1e-3, weight_decay=1e-2, warmup_steps=100,
                                     clip_norm=1.0, lr_schedule="cosine", final_lr_fraction=0.05,
                                     checkpoint_every=500, log_every=50)
    validation_fraction: float = 0.1
    validation_seed: int = 1
    styles_from: str | None = "dataset-2"


CONFIGS = {
    "default": ClassifierTrainConfig(),
    "tiny": ClassifierTrainConfig(ClassifierConfig(channels=(8, 8, 8), embedding=8),
                                  TrainConfig(steps=4, batch_size=4, learning_rate=1e-3, checkpoint_every=2, log_every=1),
                                  validation_fraction=0.0, styles_from=None),
}
