"""The generator's configurations: :data:`CONFIGS` maps a name to a :class:`TransferTrainConfig`.

* ``paper``: the paper's generator (graph encoders 64 → 128 → 256 → 512 as Motion Puzzle, the trajectory
  CNN 16 / 32 / 32, AdaIN style width 128, 3 transformer layers of width 256), AdamW lr 1e-4, weight decay
  1e-4 (the paper's); batch 32 and 100,000 steps (Motion Puzzle's batch, ASSUMED), constant rate.
* ``cpu``: reduced to train on a 2-core CPU within two hours: graph widths 16 → 32 → 64 → 64, AdaIN
  width 32, attention width 16, 3 transformer layers of width 128 (FFN 256), no dropout, batch 16,
  AdamW lr 1e-3 (300 warm-up steps, cosine decay to 5 %, clipping at 1) for 3,000 steps. The rate and
  schedule follow the ``cpu`` manifold's recipe; they were not compared against the paper's 1e-4 here.
* ``cpu-residual``: ``cpu`` with the ``hip_residual`` departure (the hip head predicts a correction to
  the trajectory motion's hip signal instead of the signal itself, :class:`GeneratorConfig`); the paper's
  head is ``cpu``'s.
* ``tiny``: a few steps, for tests; its loss stacks the motions along the batch (``stack_motions``),
  which compiles in less than half the time.
"""

from __future__ import annotations

import dataclasses

from ..nn.generator import GeneratorConfig
from ..core.train_config import TrainConfig
from .losses import LossWeights

__all__ = ["TransferTrainConfig", "CONFIGS"]


@dataclasses.dataclass(frozen=True)
class TransferTrainConfig:
    """``validation_fraction`` / ``validation_seed``: the training takes held out as a ``val`` split (the
    manifold's own, so neither model trains on them); ``styles_from``: the style windows come from the clips
    whose take starts with this prefix (Bandai dataset 2 carries the seven style labels the experiments use);
    ``contents_from``: the content windows' clips, by the same rule: ``"styles"`` (the default) the clips of
    ``styles_from``; None every training clip (Bandai dataset 1's actions among them, as contents only: a
    departure, the paper trains on one dataset's pairs) or another prefix; ``stack_motions``: the loss runs
    each network on its inputs stacked along the batch (the same loss to
    rounding; faster to compile, slower per step on a CPU: see :func:`jaxcontact.transfer.transfer_loss`)."""

    model: GeneratorConfig
    train: TrainConfig
    weights: LossWeights = LossWeights()
    validation_fraction: float = 0.1
    validation_seed: int = 1
    styles_from: str | None = "dataset-2"
    contents_from: str | None = "styles"
    stack_motions: bool = False


_CPU_MODEL = GeneratorConfig(channels=(16, 32, 64, 64), style_dim=32, attention_dim=16, width=128, layers=3, ffn=256,
                             dropout=0.0)
_CPU_TRAIN = TrainConfig(steps=3000, batch_size=16, learning_rate=1e-3, weight_decay=1e-4, warmup_steps=300,
                         clip_norm=1.0, lr_schedule="cosine", final_lr_fraction=0.05, checkpoint_every=250, log_every=25)

CONFIGS = {
    "paper": TransferTrainConfig(
        GeneratorConfig(),
        TrainConfig(steps=100000, batch_size=32, learning_rate=1e-4, weight_decay=1e-4, checkpoint_every=1000,
                    log_every=100)),
    "cpu": TransferTrainConfig(_CPU_MODEL, _CPU_TRAIN),
    "cpu-residual": TransferTrainConfig(dataclasses.replace(_CPU_MODEL, hip_residual=True), _CPU_TRAIN),
    "tiny": TransferTrainConfig(
        GeneratorConfig(channels=(4, 8, 8, 8), trajectory=(4, 8, 8), style_dim=8, attention_dim=4, width=16,
                        layers=1, heads=2, ffn=16, dropout=0.0),
        TrainConfig(steps=4, batch_size=2, learning_rate=1e-3, weight_decay=1e-4, checkpoint_every=2, log_every=1),
        validation_fraction=0.0, styles_from=None, stack_motions=True),
}
