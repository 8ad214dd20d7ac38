"""The settings of a training run (optimisation and bookkeeping), saved with every checkpoint: a plain
dataclass, so that the models' configuration presets import it without importing the training machinery
(:mod:`jaxcontact.training`: optax and orbax)."""

from __future__ import annotations

import dataclasses

import numpy as np

from .checks import check_count

__all__ = ["TrainConfig", "LR_SCHEDULES"]

LR_SCHEDULES = ("constant", "cosine")


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Optimisation and bookkeeping settings (saved with every checkpoint).

    The learning rate rises linearly from 0 over ``warmup_steps``, then is ``constant`` or follows a
    half ``cosine`` from ``learning_rate`` down to ``final_lr_fraction · learning_rate`` at step
    ``decay_steps`` (default: ``steps``; held there after it).
    """

    steps: int = 10000
    batch_size: int = 256
    learning_rate: float = 1e-4
    weight_decay: float = 1e-2
    warmup_steps: int = 0
    clip_norm: float | None = None
    seed: int = 0
    checkpoint_every: int = 1000
    keep_checkpoints: int = 3
    log_every: int = 50
    lr_schedule: str = "constant"
    final_lr_fraction: float = 0.0
    decay_steps: int | None = None

    def __post_init__(self):
        for name in ("steps", "batch_size", "checkpoint_every", "keep_checkpoints", "log_every"):
            check_count(f"TrainConfig.{name}", getattr(self, name))
        check_count("TrainConfig.warmup_steps", self.warmup_steps, 0)
        check_count("TrainConfig.decay_steps", self.decay_steps, none_ok=True)
        if not (np.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ValueError(f"TrainConfig.learning_rate must be a positive number, got {self.learning_rate!r}")
        if not (np.isfinite(self.weight_decay) and self.weight_decay >= 0):
            raise ValueError(f"TrainConfig.weight_decay must be a number of at least 0, got {self.weight_decay!r}")
        if self.clip_norm is not None and not (np.isfinite(self.clip_norm) and self.clip_norm > 0):
            raise ValueError(f"TrainConfig.clip_norm must be None or a positive number, got {self.clip_norm!r}")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"TrainConfig.lr_schedule must be one of {LR_SCHEDULES}, got {self.lr_schedule!r}")
        if not 0.0 <= self.final_lr_fraction <= 1.0:
            raise ValueError(f"TrainConfig.final_lr_fraction must lie in [0, 1], got {self.final_lr_fraction}")
        if self.lr_schedule == "cosine" and self.schedule_horizon <= self.warmup_steps:
            raise ValueError(
                f"TrainConfig: the cosine decay ends at step {self.schedule_horizon}, which is not after the "
                f"{self.warmup_steps} warm-up steps"
            )

    @property
    def schedule_horizon(self) -> int:
        """The step at which a decaying learning rate reaches its final value."""
        return self.steps if self.decay_steps is None else self.decay_steps
