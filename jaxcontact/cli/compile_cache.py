"""JAX's persistent compilation cache for every command that compiles (all but ``info``).

Compiled programs are kept in ``$JAXCONTACT_COMPILATION_CACHE`` (default: ``compilation/`` in the
package's cache folder, :func:`jaxcontact.datasets.cache_dir`), so a second ``jaxcontact project`` or
``sample`` of the same shapes loads them instead of compiling again; the contact edit's two large programs are
kept there exported too (``exported/``, :mod:`jaxcontact.core.exported`), so a second edit does not trace them
again. ``--no-compile-cache`` or ``JAXCONTACT_COMPILATION_CACHE=off`` turns both off.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["compilation_cache_dir", "enable_compilation_cache"]

OFF = ("", "0", "off", "none", "false")


def compilation_cache_dir() -> Path | None:
    """The folder the cache uses, or None when it is turned off by the environment."""
    value = os.environ.get("JAXCONTACT_COMPILATION_CACHE")
    if value is not None:
        return None if value.strip().lower() in OFF else Path(value)
    from ..datasets.cache import cache_dir

    return cache_dir() / "compilation"


def enable_compilation_cache(enabled: bool = True) -> Path | None:
    """Point JAX's persistent cache at :func:`compilation_cache_dir` (every compiled program is kept,
    however quick its compile); returns the folder, or None when off."""
    from ..core import exported

    folder = compilation_cache_dir() if enabled else None
    exported.keep_in(folder)  # the contact edit's large programs, traced once (jaxcontact.core.exported)
    if folder is None:
        return None
    import jax

    folder.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return folder
