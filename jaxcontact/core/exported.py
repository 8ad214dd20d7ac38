"""Large jitted programs kept on disk between processes, so that a second run of a command neither traces
nor lowers them again.

JAX's persistent compilation cache keeps compiled executables, but it is keyed by the lowered program: every
new process traces and lowers each jitted function again before it can look one up. For the contact edit's
two large programs (the feet solve's gradient, the Eq. 6 solve) that was 3–4 s of a 16.6 s command.
:func:`call` runs a jitted function through a :mod:`jax.export` serialisation of it kept in a folder (the
command line's compilation-cache folder; nothing is kept unless :func:`keep_in` named one): the first call
exports, writes and runs it; a later process finds the file, deserialises it (milliseconds) and runs it, and
its compile is the persistent cache's look-up as before.

A kept program is found again only by everything that decides what tracing would give: the function's module
and name, its static arguments, the structure of its arguments (pickled: the models' static fields in
full), each leaf's shape, dtype and weak type, the source of this package, the versions of jax, jaxlib,
flax, optax and optimistix, the backend and device, ``jax_enable_x64``, the default matmul precision and dtype
promotion, and ``XLA_FLAGS``. A program that
cannot be kept (an argument structure that does not pickle, a program :mod:`jax.export` refuses) is run the
ordinary way, as is every call while no folder is set. A kept file is a pickle: the folder is trusted as
JAX's own compilation cache beside it is (the user's cache folder, written by this package).
"""

from __future__ import annotations

import hashlib
import os
import pickle
from importlib import metadata
from pathlib import Path

import jax
import numpy as np

__all__ = ["keep_in", "kept_folder", "call"]

_FOLDER: Path | None = None
_RUNNERS: dict[str, tuple] = {}  # key → (jitted Exported.call, output structure): one per process
_ENVIRONMENT: list[bytes] = []  # computed once per process
SUBFOLDER = "exported"


def keep_in(folder: str | os.PathLike | None) -> Path | None:
    """Keep exported programs in ``folder`` / ``exported`` from now on (None: keep none, call as usual)."""
    global _FOLDER
    _FOLDER = None if folder is None else Path(folder) / SUBFOLDER
    return _FOLDER


def kept_folder() -> Path | None:
    """Where :func:`call` keeps programs now (None: nowhere)."""
    return _FOLDER


def _environment() -> bytes:
    if not _ENVIRONMENT:
        src = hashlib.sha256()
        root = Path(__file__).resolve().parents[1]
        for p in sorted(root.rglob("*.py")):
            src.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
        versions = []
        for dist in ("jax", "jaxlib", "flax", "optax", "optimistix"):
            try:
                versions.append(f"{dist}={metadata.version(dist)}")
            except metadata.PackageNotFoundError:
                versions.append(f"{dist}=?")
        dev = jax.devices()[0]
        _ENVIRONMENT.append(repr((src.hexdigest(), versions, jax.default_backend(), dev.device_kind,
                                  os.environ.get("XLA_FLAGS", ""))).encode())
    # what tracing reads, which a process may change between calls (jax.enable_x64 is a context)
    flags = [str(getattr(jax.config, name, None)) for name in
             ("jax_enable_x64", "jax_default_matmul_precision", "jax_numpy_dtype_promotion")]
    return _ENVIRONMENT[0] + repr(flags).encode()


def _aval(x) -> tuple:
    a = jax.api_util.shaped_abstractify(x)
    return (tuple(a.shape), np.dtype(a.dtype).str, bool(getattr(a, "weak_type", False)))


def _key(fn, static: dict, treedef, leaves) -> str | None:
    try:
        parts = pickle.dumps((getattr(fn, "__module__", "?"), getattr(fn, "__qualname__", repr(fn)),
                              sorted(static.items()), treedef, [_aval(x) for x in leaves]), protocol=4)
    except Exception:  # an argument structure or static value that does not pickle: not kept
        return None
    return hashlib.sha256(_environment() + b"\0" + parts).hexdigest()


def _write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)  # atomic: a reader finds the whole file or none


def _runner(fn, static: dict, treedef, leaves, key: str):
    path = _FOLDER / f"{getattr(fn, '__name__', 'fn')}-{key[:40]}.bin"
    if path.is_file():
        try:
            blob, out_tree = pickle.loads(path.read_bytes())
            return jax.jit(jax.export.deserialize(blob).call), out_tree
        except Exception:  # unreadable (cut short, another version): exported again below
            pass
    box = {}

    def flat(*xs):
        args, kwargs = jax.tree_util.tree_unflatten(treedef, xs)
        out, box["tree"] = jax.tree_util.tree_flatten(fn(*args, **kwargs, **static))
        return out

    try:
        # the key holds jaxlib's version and the device: custom calls (LAPACK's, in the Eq. 6 solve's linear
        # solves) need no promise of stability across versions
        exp = jax.export.export(jax.jit(flat), disabled_checks=[jax.export.DisabledSafetyCheck.custom_call("ALL")])(*leaves)
        blob = exp.serialize()
    except Exception:  # a program jax.export does not take: run the ordinary way
        return None
    try:
        _write(path, pickle.dumps((blob, box["tree"]), protocol=4))
    except OSError:  # a folder that cannot be written: this process still runs the export
        pass
    return jax.jit(exp.call), box["tree"]


def call(fn, *args, static: dict | None = None, **kwargs):
    """``fn(*args, **kwargs, **static)``, ``fn`` a jitted function and ``static`` its static arguments, run
    through its program kept on disk when :func:`keep_in` named a folder (see the module docstring); the
    same values as the plain call (the same program, compiled alike)."""
    static = {} if static is None else dict(static)
    if _FOLDER is None:
        return fn(*args, **kwargs, **static)
    leaves, treedef = jax.tree_util.tree_flatten((args, kwargs))
    key = _key(fn, static, treedef, leaves)
    if key is None:
        return fn(*args, **kwargs, **static)
    if key not in _RUNNERS:
        _RUNNERS[key] = _runner(fn, static, treedef, leaves, key)
    if _RUNNERS[key] is None:
        return fn(*args, **kwargs, **static)
    run, out_tree = _RUNNERS[key]
    # every leaf committed to the device: the outputs of one call (committed) fed to the next, as a solve's
    # state is, would otherwise be a second argument layout, compiled and kept again
    return jax.tree_util.tree_unflatten(out_tree, run(*jax.device_put(leaves, jax.devices()[0])))
