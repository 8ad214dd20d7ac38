"""Array namespaces for the maths that the JAX code and its torch twin share (quaternions, FK, the
reconstruction, the hip dials): written once over the array API standard, run with ``jax.numpy`` (inside
``jit``, ``vmap`` and ``grad``) or with torch tensors through ``array-api-compat``.

Two operations have no portable spelling and are the only places that differ by namespace: writing rows
into an array (``x.at[...].set`` in JAX, assignment into a copy in torch) and a sequential scan (the velocity
reconstruction's drift pull; see :mod:`jaxcontact.representation.reconstruct`).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from array_api_compat import array_namespace, is_torch_array

__all__ = ["namespace", "is_jax", "asarray", "set_rows", "cross"]


def namespace(*arrays):
    """The namespace to compute in: torch's (array-API wrapped) when an argument is a torch tensor, else
    ``jax.numpy`` (numpy arrays, lists and numbers become JAX arrays, as the JAX functions always did)."""
    for a in arrays:
        if is_torch_array(a):
            return array_namespace(a)
    return jnp


def is_jax(xp) -> bool:
    return xp is jnp


def asarray(xp, x, dtype=None):
    """``xp.asarray(x, dtype=dtype)``, a torch tensor of that dtype passed through as it is (its autograd
    graph and ``requires_grad`` kept)."""
    if is_torch_array(x) and (dtype is None or x.dtype == dtype):
        return x
    return xp.asarray(x) if dtype is None else xp.asarray(x, dtype=dtype)


def set_rows(x, index, values, xp):
    """``x`` with ``x[..., index, :] = values`` (``index`` a sequence of ints on the second-to-last axis), a
    new array: ``.at[].set`` in JAX, an assignment into a copy otherwise."""
    if xp is jnp:
        return x.at[..., np.asarray(index), :].set(values)
    out = x.clone()
    out[..., list(index), :] = values
    return out


def cross(a, b, xp):
    """The cross product along the last axis (broadcasting)."""
    if xp is jnp or xp is np:
        return xp.cross(a, b)
    return xp.linalg.cross(a, b)
