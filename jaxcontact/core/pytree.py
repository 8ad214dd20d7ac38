"""Model bundles as pytrees: parameters and statistics are leaves, configurations are static.

A bundle class is a frozen dataclass registered with :func:`bundle`: its ``data`` fields (parameters,
normalisation statistics, a :class:`~jaxcontact.core.skeleton.Skeleton`, itself a pytree) are traced by
``jit``, mapped by ``vmap`` and differentiated by ``grad``; every other field is static auxiliary data
that must be hashable (two bundles with equal static fields share compiled code). Free-form metadata
(a model card, training provenance) travels as :class:`Info`, a read-only mapping hashed by its JSON text.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping

import jax

__all__ = ["Info", "bundle"]


class Info(Mapping):
    """A read-only, hashable mapping of JSON-like values (a model's metadata)."""

    __slots__ = ("_data", "_key")

    def __init__(self, data=None):
        data = dict(data or {})
        self._data = data
        self._key = json.dumps(data, sort_keys=True, default=str)

    def __getitem__(self, k):
        return self._data[k]

    def __iter__(self):
        return iter(self._data)

    def __len__(self):
        return len(self._data)

    def __hash__(self):
        return hash(self._key)

    def __eq__(self, other):
        if isinstance(other, Info):
            return self._key == other._key
        return isinstance(other, Mapping) and dict(self._data) == dict(other)

    def __repr__(self):
        return f"Info({self._data!r})"

    def to_dict(self) -> dict:
        return dict(self._data)


def bundle(*data_fields: str):
    """Class decorator: a frozen dataclass whose ``data_fields`` are pytree children and whose other
    fields are static."""

    def wrap(cls):
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = set(data_fields) - set(names)
        if unknown:
            raise TypeError(f"{cls.__name__} has no fields {sorted(unknown)}")
        meta = [n for n in names if n not in data_fields]
        return jax.tree_util.register_dataclass(cls, data_fields=list(data_fields), meta_fields=meta)

    return wrap
