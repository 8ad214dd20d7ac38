"""One protocol for every model's files: a bundle (``NAME.msgpack`` parameters + ``NAME.json`` metadata) or a
training workdir, read and written the same way for f_δ, the manifold, the style-transfer generator and the
style classifier.

The metadata of a bundle (schema :data:`FORMAT` version :data:`VERSION`)::

    {"format": "jaxcontact-model", "version": 1, "model": "<kind>",
     "model_config": {...},            # the network's configuration (the dataclass, as JSON)
     "dtype": "float32",               # how the parameters are stored (the manifold may use bfloat16)
     "arrays": {"hip_std": [...], ...},# statistics the model normalises by (float32 when read)
     "settings": {...},                # everything else the model is rebuilt from (skeleton, window, labels,
                                       # the files it works through, and "rules": its InferenceRules)
     "info": {...}}                    # the model card: provenance, held-out numbers, licence

Files written before the schema (no ``format`` key; f_δ's with ``config`` for ``model_config``) are read
as version 0: their array and setting keys are sorted by name. A file of a newer version than this package
reads is refused with both versions named. Reading a bundle imports flax's serialisation only; a workdir's
checkpoints go through :mod:`jaxcontact.io.checkpoints` (orbax), so inference never imports the trainer.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from .storage import MODEL_KINDS, atomic_write, bundle_metadata, expect_model

__all__ = ["FORMAT", "VERSION", "ModelFile", "write_model", "read_model", "describe_model", "metadata", "upgrade_metadata",
           "card_rule_mismatches"]

FORMAT = "jaxcontact-model"
VERSION = 1
# version 0 (no schema): the keys that held arrays; every other key but these and the card was a setting
_V0_ARRAYS = ("hip_std", "feature_mean", "feature_std", "encoder_mean", "encoder_std")
_V0_RULES = ("drift_gain", "trajectory_dial", "contact_dial", "slow_frames", "style_dial")
_MISSING = object()


@dataclasses.dataclass(frozen=True)
class ModelFile:
    """A model's stored form, read by :func:`read_model`: enough to rebuild it without its parameters, and
    :meth:`params` to read them.

    Attributes:
        path: the ``.msgpack`` file or the workdir.
        kind: the model kind (a key of :data:`~jaxcontact.io.storage.MODEL_KINDS`).
        version: the metadata schema's version (0: written before the schema).
        config: the network's configuration as JSON.
        arrays: the statistics, float32 arrays by name.
        settings: the other values the model is rebuilt from.
        info: the model card (a workdir's: its step and folder, and the validation numbers it saved).
        dtype: how the parameters are stored.
        step: for a workdir, the checkpoint's step (None: the latest); None for a bundle.
    """

    path: Path
    kind: str
    version: int
    config: dict
    arrays: dict
    settings: dict
    info: dict
    dtype: str = "float32"
    step: int | None = None

    @property
    def is_workdir(self) -> bool:
        return self.path.is_dir()

    def array(self, name: str) -> np.ndarray:
        if name not in self.arrays:
            raise ValueError(f"{self.path}: its metadata has no {name!r} (a {MODEL_KINDS[self.kind]} needs it)")
        return self.arrays[name]

    def setting(self, name: str, default: Any = _MISSING):
        if name in self.settings:
            return self.settings[name]
        if default is _MISSING:
            raise ValueError(f"{self.path}: its metadata has no {name!r} (a {MODEL_KINDS[self.kind]} needs it)")
        return default

    def params(self, template):
        """``(params, step)``: the parameters, float32, shaped as ``template`` (arrays or
        ``jax.ShapeDtypeStruct``), and for a workdir the checkpoint's step (None for a bundle)."""
        import jax

        step = None
        if self.is_workdir:
            from .checkpoints import restore_params

            params, step = restore_params(self.path, template, self.step)
        else:
            from flax import serialization

            try:
                params = serialization.from_bytes(template, self.path.read_bytes())
            except Exception as e:  # msgpack raises several kinds
                raise ValueError(f"{self.path}: not a parameter file of this model ({type(e).__name__}: {e})") from None
        return jax.tree_util.tree_map(lambda a: np.asarray(a, np.float32), params), step


def _arrays(d: dict) -> dict:
    return {k: np.asarray(v, np.float32) for k, v in d.items()}


def _from_v1(path: Path, meta: dict) -> ModelFile:
    version = meta.get("version")
    if not isinstance(version, int) or version < 1:
        raise ValueError(f"{path}: metadata version {version!r} is not one this package reads (it reads 0 to {VERSION})")
    if version > VERSION:
        raise ValueError(f"{path}: metadata version {version} is newer than this package reads ({VERSION}); "
                         "update jaxcontact")
    for key in ("model_config", "arrays", "settings"):
        if not isinstance(meta.get(key), dict):
            raise ValueError(f"{path}: its metadata has no {key!r} object")
    return ModelFile(path, meta["model"], version, meta["model_config"], _arrays(meta["arrays"]), dict(meta["settings"]),
                     dict(meta.get("info") or {}), meta.get("dtype", "float32"))


def _from_v0(path: Path, meta: dict, kind: str) -> ModelFile:
    config = meta.get("model_config", meta.get("config"))
    if not isinstance(config, dict):
        raise ValueError(f"{path}: its metadata has no model configuration ('model_config')")
    skip = {"model", "model_config", "config", "info", "dtype", "train", *_V0_ARRAYS}
    settings = {k: v for k, v in meta.items() if k not in skip}
    rules = {k: settings.pop(k) for k in _V0_RULES if k in settings}
    if rules:
        settings["rules"] = rules
    return ModelFile(path, kind, 0, config, _arrays({k: meta[k] for k in _V0_ARRAYS if k in meta}), settings,
                     dict(meta.get("info") or {}), meta.get("dtype", "float32"))


def read_model(path, kind: str, step: int | None = None) -> ModelFile:
    """The stored form of a model of ``kind`` at ``path`` (a bundle's ``.msgpack``, or a training workdir and
    optionally its checkpoint ``step``). Errors name the path: a missing file, metadata of another kind or of
    none (:class:`~jaxcontact.io.storage.ModelKindError`), a version this package does not read."""
    path = Path(path)
    if path.is_dir():
        from .checkpoints import workdir_config

        meta = workdir_config(path, kind)
        out = _from_v1(path, meta) if "format" in meta else _from_v0(path, meta, kind)
        info = {"workdir": str(path)}
        if "validation" in meta:
            info["validation"] = meta["validation"]
        return dataclasses.replace(out, info=info, step=step)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no {MODEL_KINDS[kind]} here (a training workdir or a .msgpack file)")
    if step is not None:
        raise ValueError(f"{path}: a .msgpack file holds one set of weights; step applies to training workdirs")
    meta = expect_model(bundle_metadata(path), path, kind)
    if "format" in meta:
        if meta["format"] != FORMAT:
            raise ValueError(f"{path}: metadata format {meta['format']!r}, not {FORMAT!r}")
        return _from_v1(path, meta)
    return _from_v0(path, meta, kind)


def _plain(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def metadata(kind: str, *, config, arrays: dict | None = None, settings: dict | None = None, info=None,
             dtype: str = "float32") -> dict:
    """The metadata :func:`write_model` writes (version :data:`VERSION`); ``config`` a dataclass or dict."""
    if kind not in MODEL_KINDS:
        raise ValueError(f"unknown model kind {kind!r}; the kinds are {sorted(MODEL_KINDS)}")
    cfg = dataclasses.asdict(config) if dataclasses.is_dataclass(config) else dict(config)
    info = info.to_dict() if hasattr(info, "to_dict") else dict(info or {})
    return {"format": FORMAT, "version": VERSION, "model": kind, "model_config": _plain(cfg), "dtype": dtype,
            "arrays": {k: np.asarray(v, np.float32).tolist() for k, v in (arrays or {}).items()},
            "settings": _plain(dict(settings or {})), "info": _plain(info)}


def write_model(path, kind: str, params, *, config, arrays: dict | None = None, settings: dict | None = None,
                info=None, dtype: str = "float32") -> None:
    """Write a bundle: ``path`` (the parameters as Flax msgpack, float32 or ``bfloat16``) and ``path`` with
    suffix ``.json`` (:func:`metadata`), each atomically; the parameters first, so a crash between the two
    leaves the old metadata beside new weights only if the shapes agree, which loading checks."""
    import jax
    import jax.numpy as jnp
    from flax import serialization

    if dtype not in ("float32", "bfloat16"):
        raise ValueError(f"dtype must be 'float32' or 'bfloat16', got {dtype!r}")
    meta = metadata(kind, config=config, arrays=arrays, settings=settings, info=info, dtype=dtype)
    text = json.dumps(meta, allow_nan=False).encode()  # a NaN statistic is an error, not invalid JSON
    cast = jnp.bfloat16 if dtype == "bfloat16" else jnp.float32
    params = jax.tree_util.tree_map(lambda a: np.asarray(jnp.asarray(a, cast)), jax.device_get(params))
    path = Path(path)
    atomic_write(path, serialization.to_bytes(params))
    atomic_write(path.with_suffix(".json"), text)


def card_rule_mismatches(card: dict, rules: dict) -> list[tuple[str, Any, Any]]:
    """``(field, the card's value, the file's)`` for each of ``rules`` (``{InferenceRules field: value}``, the
    rules a file is to carry) that differs from the rules a model card's held-out numbers were measured by: the
    ``held_out`` keys of the same names, a dial the card leaves out being the paper's (``"code"``, as on every
    card written before the dials were recorded) and a gain it leaves out unchecked."""
    from ..core.rules import InferenceRules

    held, paper = card.get("held_out", {}), InferenceRules.paper()
    out = []
    for name, value in rules.items():
        recorded = held.get(name, getattr(paper, name) if name.endswith("_dial") else None)
        if recorded is not None and recorded != value:
            out.append((name, recorded, value))
    return out


def describe_model(path) -> dict:
    """What a model file or workdir holds, without its parameters: kind, schema version, configuration,
    statistics' shapes, settings (the skeleton by its joint count) and model card; for ``jaxcontact info``."""
    from .storage import ModelKindError, model_kind

    path = Path(path)
    if path.is_dir():
        from .checkpoints import workdir_config

        kind = model_kind(workdir_config(path))
    else:
        kind = model_kind(bundle_metadata(path))
    if kind is None:
        raise ModelKindError(f"{path}: no jaxcontact metadata")
    m = read_model(path, kind)
    settings = dict(m.settings)
    if isinstance(settings.get("skeleton"), dict):
        settings["skeleton"] = f"{len(settings['skeleton'].get('names', []))} joints"
    return {"path": str(path), "kind": kind, "description": MODEL_KINDS[kind], "version": m.version,
            "dtype": m.dtype, "model_config": m.config, "arrays": {k: list(v.shape) for k, v in m.arrays.items()},
            "settings": settings, "info": m.info}


def upgrade_metadata(path) -> bool:
    """Rewrite a bundle's ``.json`` written before the schema (version 0) as version :data:`VERSION`, the
    parameter file untouched; the same keys' values, sorted into the schema's groups (its drift gain and
    dials become its ``rules``). Returns False when it already is the current version."""
    from ..core.rules import InferenceRules
    from .storage import model_kind

    path = Path(path)
    kind = model_kind(bundle_metadata(path))
    if kind is None:
        from .storage import ModelKindError

        raise ModelKindError(f"{path}: no jaxcontact metadata")
    m = read_model(path, kind)
    if m.version == VERSION:
        return False
    settings = dict(m.settings)
    if "rules" in settings:
        settings["rules"] = InferenceRules(**settings["rules"]).to_dict()
    meta = metadata(kind, config=m.config, arrays=m.arrays, settings=settings, info=m.info, dtype=m.dtype)
    atomic_write(path.with_suffix(".json"), json.dumps(meta, allow_nan=False).encode())
    return True
