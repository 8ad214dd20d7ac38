"""Writing files safely, and storing skeletons and model parameters.

Every file the package writes goes through :func:`atomic_write`: the bytes are written to a temporary
name in the target folder, flushed to disk and renamed over the target, so a crash or an error never
leaves a half-written file and an existing file is only ever replaced whole.

A *bundle* is a model's parameters in ``NAME.msgpack`` (Flax serialisation) with ``NAME.json`` beside it
(configuration, statistics, model card); :mod:`jaxcontact.io.bundles` reads and writes both, for every model.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ..core.skeleton import Skeleton

__all__ = ["MODEL_KINDS", "ModelKindError", "model_kind", "expect_model", "atomic_write", "write_json_atomic", "skeleton_to_json", "skeleton_from_json",
           "bundle_metadata"]


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    Raises ``IsADirectoryError`` when ``path`` is a folder and ``FileNotFoundError`` when its folder does
    not exist (folders are never created implicitly: a typo in an output path is an error, not a new tree).
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{path}: is a folder, not a file name")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path}: the folder {path.parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp creates 0600; give the file the usual permissions
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_json_atomic(path, obj, indent: int | None = 2) -> None:
    """``obj`` as JSON at ``path`` (atomically; the folder is created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, json.dumps(obj, indent=indent).encode())


def skeleton_to_json(s: Skeleton) -> dict:
    """Names, parents, offsets and end sites as plain JSON values."""
    return {"names": list(s.names), "parents": list(s.parents), "offsets": np.asarray(s.offsets).tolist(),
            "end_sites": [[j, list(o)] for j, o in s.end_sites]}


def skeleton_from_json(d: dict, dtype=np.float32) -> Skeleton:
    """Inverse of :func:`skeleton_to_json` (end sites optional)."""
    return Skeleton(tuple(d["names"]), tuple(d["parents"]), np.asarray(d["offsets"], dtype),
                    tuple((int(j), tuple(float(v) for v in o)) for j, o in d.get("end_sites", ())))


def bundle_metadata(path) -> dict:
    """The ``.json`` beside a bundle's ``.msgpack`` (a clear error when either is missing)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such model file")
    meta_path = path.with_suffix(".json")
    if not meta_path.is_file():
        raise FileNotFoundError(f"{path}: its metadata {meta_path.name} is missing beside it")
    try:
        return json.loads(meta_path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{meta_path}: not valid JSON ({e})") from None


MODEL_KINDS = {"contact_net": "contact network f_δ", "manifold": "manifold", "transfer": "style-transfer generator",
               "style_classifier": "style classifier"}


class ModelKindError(ValueError):
    """A model file or workdir that holds another kind of model than the one asked for, or no jaxcontact
    model at all (the command line's exit status 2)."""


def model_kind(meta: dict) -> str | None:
    """The kind of model a bundle's or workdir's metadata describes (a key of :data:`MODEL_KINDS`), or None
    when it is no jaxcontact metadata; f_δ files written before the key existed have ``config`` and
    ``hip_std`` alone."""
    kind = meta.get("model") if isinstance(meta, dict) else None
    if kind is None and isinstance(meta, dict) and "config" in meta and "hip_std" in meta:
        return "contact_net"
    return kind if kind in MODEL_KINDS else None


def expect_model(meta: dict, path, kind: str) -> dict:
    """``meta`` when it describes a model of ``kind``; else a :class:`ModelKindError` naming both kinds."""
    got = model_kind(meta)
    if got == kind:
        return meta
    if got is None:
        raise ModelKindError(f"{path}: no jaxcontact metadata (expected a {MODEL_KINDS[kind]})")
    raise ModelKindError(f"{path} holds a {MODEL_KINDS[got]}, not a {MODEL_KINDS[kind]}")
