"""Style transfer: the generator G(M_s, M_ct, M_h) decoded through the frozen manifold (main paper §3)."""

from .configs import CONFIGS, TransferTrainConfig
from .losses import LossWeights, gram, ground_path, style_loss, transfer_loss
from .model import (DEFAULT_TRANSFER, TransferModel, contact_code, decode_motion, encoder_input, generate, hide_root,
                    load, style_codes, trajectory_code)
from .train import TrainingPairs, train_transfer

__all__ = ["CONFIGS", "TransferTrainConfig", "LossWeights", "gram", "ground_path", "style_loss", "transfer_loss",
           "DEFAULT_TRANSFER", "TransferModel", "contact_code", "decode_motion", "encoder_input", "generate",
           "hide_root", "load", "style_codes", "trajectory_code", "TrainingPairs", "train_transfer"]
