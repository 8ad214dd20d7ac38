"""The PyTorch bridge commands: ``export-torch`` (a TorchScript or torch.export file plain torch loads) and
``import-torch`` (a torch state dict back into a bundled model)."""

from __future__ import annotations

import io
from pathlib import Path

from . import UsageError

__all__ = ["cmd_export_torch", "cmd_import_torch"]


def _torch():
    try:
        import torch
    except ImportError:
        raise UsageError("this command needs PyTorch: pip install -e '.[torch]' (torch==2.13.0)") from None
    return torch


def cmd_export_torch(args) -> int:
    torch = _torch()
    from .. import fdelta, manifold
    from ..io.storage import atomic_write
    from ..torch import exported_program, frame_range, to_torch, torchscript

    out = Path(args.output)
    program = out.suffix.lower() == ".pt2"
    if not program and out.suffix.lower() != ".pt":
        raise UsageError(f"-o {out}: write a .pt (TorchScript, torch.jit.load) or a .pt2 (torch.export, torch.export.load)")
    model = fdelta.load(args.checkpoint) if args.model == "fdelta" else manifold.load(args.checkpoint)
    buf = io.BytesIO()
    if program:
        ep = exported_program(model)
        torch.export.save(ep, buf)
    else:
        import warnings

        with warnings.catch_warnings():  # said in the message below, once, instead of torch's warning
            warnings.filterwarnings("ignore", message=".*torch.jit.save. is deprecated", category=DeprecationWarning)
            torch.jit.save(torchscript(model), buf)
    atomic_write(out, buf.getvalue())
    if args.state_dict:
        _, sd = to_torch(model)
        buf = io.BytesIO()
        torch.save(sd, buf)
        atomic_write(Path(args.state_dict), buf.getvalue())
    T = 64
    what = ("raw hip (B, T, 3) -> contact probabilities (B, T, 2), left first" if args.model == "fdelta"
            else f"(z (B, {', '.join(map(str, model.latent_shape(T)))}), raw hip (B, T, 3)) -> raw features (B, T, {12 * model.num_joints})")
    if program:
        lo, hi = frame_range(ep)
        kind = f"torch.export program, torch.export.load(path).module() it; T from {lo} to {'any' if hi is None else hi}"
    else:
        kind = "TorchScript, torch.jit.load it (deprecated in torch 2.13: -o FILE.pt2 writes a torch.export program)"
    print(f"{args.output}: {kind}; {what}" + (f"; state dict in {args.state_dict}" if args.state_dict else ""))
    return 0


def cmd_import_torch(args) -> int:
    import dataclasses

    torch = _torch()
    from .. import fdelta, manifold
    from ..torch import from_torch

    sd = torch.load(args.state_dict, map_location="cpu", weights_only=True)
    if not isinstance(sd, dict):
        raise ValueError(f"{args.state_dict}: not a state dict (a mapping of names to tensors)")
    stage = fdelta if args.model == "fdelta" else manifold
    like = stage.load(args.like)
    cfg = like.config  # the network of the model the statistics come from, unless --config names another
    if args.config:
        if args.config not in stage.CONFIGS:
            raise UsageError(f"--config {args.config}: the {args.model} configurations are {sorted(stage.CONFIGS)}")
        cfg = stage.CONFIGS[args.config].model
        if args.model == "manifold":
            cfg = dataclasses.replace(cfg, variant=args.variant)
    model = from_torch(sd, cfg, like=like)
    model = dataclasses.replace(model, info={**model.info.to_dict(), "imported_from": str(args.state_dict)})
    model.save(args.output)
    print(f"{args.output}: {args.model} from {args.state_dict} (statistics and skeleton of {args.like or 'the bundled model'})")
    return 0
