"""Datasets: adapters for the shared motion-capture sets, a take-level split, fixed-length windows,
normalisation statistics and an on-disk cache.

:func:`build_dataset` encodes every clip (batched, one compiled function per length bucket), cuts
windows, splits by take (stratified by style and content, seeded) and computes statistics on the
training split only. Results are cached under :func:`cache_dir` keyed by a hash of the inputs and the
configuration; the data folders are never written to.
"""

from .build import DatasetConfig, NormStats, WindowDataset, build_dataset
from .cache import cache_dir
from .sources import DATASETS, ClipSource, bandai_sources, discover, mocap_dir, style100_sources, xia_sources
from .split import split_by_take

__all__ = [
    "DATASETS", "ClipSource", "DatasetConfig", "NormStats", "WindowDataset", "bandai_sources", "build_dataset",
    "cache_dir", "discover", "mocap_dir", "split_by_take", "style100_sources", "xia_sources",
]
