"""PyTorch twins of the networks (optional: ``pip install -e '.[torch]'``; nothing else in the package
imports this subpackage): the same f_δ, manifold, style-transfer generator and style classifier in torch, weights both ways,
self-contained exports of f_δ and the manifold's decoder, the representation functions the manifold's
losses need, and the reconstruction of an animation from the features (:mod:`jaxcontact.torch.reconstruct`).

    from jaxcontact.torch import to_torch, from_torch
    module, state_dict = to_torch(jaxcontact.load_manifold())
"""

try:
    import torch  # noqa: F401
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("jaxcontact.torch needs PyTorch: pip install 'jaxcontact[torch]' (torch==2.13.0)") from e

from .convert import (DecodeExport, FdeltaExport, export_example, export_module, exported_program, flax_to_state_dict, frame_range,
                      from_torch, state_dict_to_flax, to_torch, torchscript, transfer_module)
from .generator import Generator, Transfer
from .nets import Block, ContactNet, Manifold, Stack, StyleNet
from .reconstruct import Animation, animation_module
from .representation import integrate_hip, manifold_loss, velocity_placement

__all__ = ["DecodeExport", "FdeltaExport", "export_example", "export_module", "exported_program", "flax_to_state_dict",
           "frame_range", "from_torch", "state_dict_to_flax", "to_torch", "torchscript", "transfer_module", "Block", "ContactNet", "Generator", "Manifold", "Transfer", "Stack", "StyleNet", "integrate_hip", "manifold_loss", "velocity_placement",
           "Animation", "animation_module"]
