"""Style transfer: the generator G(M_s, M_ct, M_h) decoded through the frozen manifold (main paper §3),
with three dials (:func:`transfer`, :func:`transfer_clip`); the evaluation of the paper's experiments is in
:mod:`jaxcontact.evaluation.transfer`."""

from .api import Transferred, gait_phase, lock_output_feet, retime, slow_part, transfer, transfer_clip
from .configs import CONFIGS, TransferTrainConfig
from .losses import LossWeights, foot_slide, gram, ground_path, style_loss, transfer_loss
from .model import (CONTACT_DIALS, DEFAULT_TRANSFER, TRAJECTORY_DIALS, TransferModel, contact_code, decode_motion, departures, encoder_input, generate,
                    hide_root, load, style_codes, trajectory_code)

__all__ = ["CONFIGS", "TransferTrainConfig", "LossWeights", "foot_slide", "gram", "ground_path", "style_loss", "transfer_loss",
           "DEFAULT_TRANSFER", "TRAJECTORY_DIALS", "CONTACT_DIALS", "TransferModel", "contact_code", "decode_motion", "departures", "encoder_input", "generate",
           "hide_root", "load", "style_codes", "trajectory_code", "TrainingPairs", "train_transfer", "Transferred",
           "transfer", "transfer_clip", "lock_output_feet", "slow_part", "gait_phase", "retime"]

# the training side is imported when first asked for: loading and running a model never imports the trainer
# (optax, orbax)
_LAZY = {"TrainingPairs": ".train", "train_transfer": ".train"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
