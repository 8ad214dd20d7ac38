"""Building the windowed dataset: load and prepare every clip, encode and label it in batches, cut
windows, split by take and compute normalisation statistics on the training split."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable

import numpy as np

from ..core.batching import bucket_size, pad_frames
from ..core.checks import check_count
from ..core.motion import Motion
from ..core.profiles import MOTION_PUZZLE_CMU_JOINTS, get_profile
from ..core.skeleton import Skeleton
from ..io.bvh import load_bvh
from ..io.storage import skeleton_from_json, skeleton_to_json
from ..representation.clip import encode_labelled
from ..representation.contacts import EPS_H, EPS_V
from ..representation.features import joint_index
from ..representation.prepare import prepare
from .cache import cache_dir, cache_key, is_cached, load_cached, save_cached
from .sources import ClipSource, discover
from .split import split_by_take, split_flag

__all__ = ["DatasetConfig", "NormStats", "WindowDataset", "build_dataset"]


@dataclasses.dataclass(frozen=True)
class DatasetConfig:
    """Windowing and labelling parameters (all part of the cache key)."""

    window: int = 64
    stride: int = 32
    test_fraction: float = 0.1
    seed: int = 0
    joints: str | None = None  # None: all joints; "motion_puzzle": the 21-joint CMU subset
    eps_v: float = EPS_V
    eps_h: float = EPS_H

    def __post_init__(self):
        for name in ("window", "stride"):
            check_count(f"DatasetConfig.{name}", getattr(self, name), what="a whole number of frames")
        if not 0.0 <= self.test_fraction < 1.0:
            raise ValueError(f"DatasetConfig.test_fraction must lie in [0, 1), got {self.test_fraction!r}")
        if not (self.eps_v > 0 and self.eps_h > 0):
            raise ValueError(f"DatasetConfig.eps_v and eps_h must be positive, got {self.eps_v!r}, {self.eps_h!r}")


@dataclasses.dataclass(frozen=True)
class NormStats:
    """Training-split statistics. ``feature_std`` is pooled within each 3-vector group
    (position, velocity, forward, up of each joint); ``hip_std`` pools (v_x, v_z) and keeps ω apart."""

    feature_mean: np.ndarray  # (J, 12)
    feature_std: np.ndarray  # (J, 12)
    hip_mean: np.ndarray  # (3,)
    hip_std: np.ndarray  # (3,)

    def to_json(self):
        return {k: np.asarray(v).tolist() for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_json(cls, d):
        return cls(**{k: np.asarray(v, np.float32) for k, v in d.items()})


def _stats(features, hip) -> NormStats:
    f = features.astype(np.float64)
    mean = f.mean(axis=0)
    J = f.shape[1]
    var = ((f - mean) ** 2).mean(axis=0).reshape(J, 4, 3).mean(axis=-1)  # pooled per group
    std = np.repeat(np.sqrt(var), 3, axis=-1).reshape(J, 12)
    std = np.maximum(std, 1e-4)
    h = hip.astype(np.float64)
    hm = h.mean(axis=0)
    hs = np.sqrt(np.array([((h[:, :2] - hm[:2]) ** 2).mean(), ((h[:, :2] - hm[:2]) ** 2).mean(), ((h[:, 2] - hm[2]) ** 2).mean()]))
    return NormStats(mean.astype(np.float32), std.astype(np.float32), hm.astype(np.float32), np.maximum(hs, 1e-6).astype(np.float32))


@dataclasses.dataclass
class WindowDataset:
    """Per-frame arrays of all clips concatenated, plus a window table.

    Attributes:
        features: ``(N, J, 12)`` float32; hip: ``(N, 3)``; contacts: ``(N, 2)`` uint8 (left, right);
        root_pos: ``(N, 3)``; root_yaw: ``(N,)``; floor: ``(C,)`` per clip.
        clip_start: ``(C + 1,)`` offsets of each clip's frames.
        windows: ``(W, 2)`` (clip index, first frame within the clip).
        test: ``(C,)`` 1 for held-out takes.
        sources, skeleton, profile, config, stats: what built it.
    """

    features: np.ndarray
    hip: np.ndarray
    contacts: np.ndarray
    root_pos: np.ndarray
    root_yaw: np.ndarray
    floor: np.ndarray
    clip_start: np.ndarray
    windows: np.ndarray
    test: np.ndarray
    sources: list
    skeleton: Skeleton
    profile: str
    config: DatasetConfig
    stats: NormStats
    skipped: list

    @property
    def num_clips(self) -> int:
        return len(self.sources)

    def clip_slice(self, c: int) -> slice:
        return slice(int(self.clip_start[c]), int(self.clip_start[c + 1]))

    def window_ids(self, split: str = "all") -> np.ndarray:
        """Indices into ``windows`` for ``train``, ``test``, ``val`` (see :meth:`with_validation`) or ``all``."""
        if split == "all":
            return np.arange(len(self.windows))
        return np.nonzero(self.test[self.windows[:, 0]] == split_flag(split))[0]

    def clip_ids(self, split: str = "all") -> np.ndarray:
        if split == "all":
            return np.arange(self.num_clips)
        return np.nonzero(self.test == split_flag(split))[0]

    def with_validation(self, fraction: float, seed: int = 1) -> "WindowDataset":
        """The same dataset with ``fraction`` of the training takes moved to a ``val`` split (by take,
        stratified like the test split, seeded); the test split and the statistics are unchanged (they
        stay those of the full training split). ``fraction`` 0 returns the dataset as it is."""
        if not 0.0 <= fraction < 1.0:
            raise ValueError(f"validation fraction must be in [0, 1), got {fraction}")
        if fraction == 0.0:
            return self
        if np.any(self.test == 2):
            raise ValueError("this dataset already has a validation split")
        train = np.nonzero(self.test == 0)[0]
        val = split_by_take([self.sources[i] for i in train], fraction, seed)
        flags = self.test.copy()
        flags[train[val == 1]] = 2
        return dataclasses.replace(self, test=flags)

    def window_starts(self, split: str = "all") -> np.ndarray:
        """Every ``(clip, first frame)`` at which a whole window fits in the clips of ``split``, not
        only the stride grid of ``windows``: ``(M, 2)``. For training on windows at random offsets."""
        out = []
        T = self.config.window
        for c in self.clip_ids(split):
            n = int(self.clip_start[c + 1] - self.clip_start[c]) - T + 1
            if n > 0:
                out.append(np.stack([np.full(n, c), np.arange(n)], axis=1))
        return np.concatenate(out).astype(np.int64) if out else np.zeros((0, 2), np.int64)

    def batch(self, window_ids) -> dict:
        """Gather windows: ``features (B, T, J, 12)``, ``hip (B, T, 3)``, ``contacts (B, T, 2)``."""
        return self.gather(self.windows[np.asarray(window_ids)])

    def gather(self, starts) -> dict:
        """Like :meth:`batch`, for ``(B, 2)`` ``(clip, first frame)`` pairs."""
        w = np.asarray(starts)
        if np.any(w[:, 1] + self.config.window > self.clip_start[w[:, 0] + 1] - self.clip_start[w[:, 0]]):
            raise ValueError("a window runs past the end of its clip")
        rows = self.clip_start[w[:, 0]] + w[:, 1]
        idx = rows[:, None] + np.arange(self.config.window)[None, :]
        return {
            "features": np.asarray(self.features[idx]),
            "hip": np.asarray(self.hip[idx]),
            "contacts": np.asarray(self.contacts[idx]),
        }


def _load_source(src: ClipSource, joints) -> Motion:
    m = load_bvh(src.path)
    stop = m.num_frames if src.stop is None else min(src.stop, m.num_frames)
    start = min(max(src.start, 0), max(stop - 1, 0))
    if start or stop != m.num_frames:
        m = m.replace(rotations=m.rotations[start:stop], translations=m.translations[start:stop])
    return prepare(m, get_profile(src.profile), joints=joints)


def _encode_group(motions, idx, config, batch=16):
    """Encode clips of one length bucket in fixed-size batches (one compile per bucket)."""
    size = bucket_size(max(m.num_frames for m in motions))
    out = []
    for b in range(0, len(motions), batch):
        chunk = motions[b : b + batch]
        gqs, gps, lens = [], [], []
        for m in chunk:
            gq, gp = m.global_transforms()
            gqs.append(pad_frames(gq, size))
            gps.append(pad_frames(gp, size))
            lens.append(m.num_frames)
        while len(gqs) < batch:  # pad the batch too, so every call has the same shape
            gqs.append(gqs[-1])
            gps.append(gps[-1])
            lens.append(lens[-1])
        gq, gp, L = np.stack(gqs), np.stack(gps), np.asarray(lens)
        enc, con = encode_labelled(gq, gp, idx, L, config.eps_v, config.eps_h)
        for k, m in enumerate(chunk):
            F = m.num_frames
            out.append((enc[0][k, :F], enc[1][k, :F], con[k, :F], enc[2][k, :F], enc[3][k, :F], enc[4][k]))
    return out


def build_dataset(
    paths=None,
    config: DatasetConfig = DatasetConfig(),
    dataset: str | None = None,
    sources: list[ClipSource] | None = None,
    cache: Path | str | None | bool = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> WindowDataset:
    """Build (or load from the cache) the windowed dataset of the clips under ``paths``.

    Args:
        paths: folders or files (see :func:`discover`); or pass ``sources`` directly.
        config: windowing, split and contact parameters.
        dataset: force an adapter (``bandai``, ``100style``, ``xia``).
        cache: a cache folder; ``None`` uses :func:`cache_dir`; ``False`` disables caching.
        progress: called as ``progress(stage, done, total)``.
    """
    if sources is None:
        sources = discover(paths, dataset)
    if not sources:
        raise ValueError("no clips to build a dataset from")
    profiles = {s.profile for s in sources}
    if len(profiles) != 1:
        raise ValueError(f"clips of several skeletons in one dataset: {sorted(profiles)}")
    joints = MOTION_PUZZLE_CMU_JOINTS if config.joints == "motion_puzzle" else None
    if config.joints not in (None, "motion_puzzle"):
        raise ValueError(f"unknown joint subset {config.joints!r}")
    key = cache_key(sources, config)
    root = None if cache is False else Path(cache if cache is not None else cache_dir()) / "datasets" / key
    if root is not None and is_cached(root):
        return _from_cache(root)

    profile = get_profile(next(iter(profiles)))
    motions, skipped, kept = [], [], []
    for i, src in enumerate(sources):
        m = _load_source(src, joints)
        if motions and m.skeleton.names != motions[0].skeleton.names:
            raise ValueError(f"{src.path}: skeleton differs from {kept[0].path}")
        motions.append(m)
        kept.append(src)
        if progress:
            progress("load", i + 1, len(sources))
    idx = joint_index(motions[0].skeleton, profile)
    buckets: dict = {}
    for i, m in enumerate(motions):
        buckets.setdefault(bucket_size(m.num_frames), []).append(i)
    results = [None] * len(motions)
    done = 0
    for size in sorted(buckets):
        ids = buckets[size]
        for i, r in zip(ids, _encode_group([motions[i] for i in ids], idx, config)):
            results[i] = r
        done += len(ids)
        if progress:
            progress("encode", done, len(motions))
    lengths = np.array([m.num_frames for m in motions])
    clip_start = np.concatenate([[0], np.cumsum(lengths)])
    cat = [np.concatenate([r[k] for r in results]) for k in range(5)]
    floor = np.array([r[5] for r in results], np.float32)
    windows = []
    for c, F in enumerate(lengths):
        if F < config.window:
            skipped.append(kept[c].path)
        for s in range(0, F - config.window + 1, config.stride):
            windows.append((c, s))
    windows = np.asarray(windows, np.int64).reshape(-1, 2)
    test = split_by_take(kept, config.test_fraction, config.seed)
    train_rows = np.concatenate([np.arange(clip_start[c], clip_start[c + 1]) for c in np.nonzero(test == 0)[0]])
    stats = _stats(cat[0][train_rows], cat[1][train_rows])
    ds = WindowDataset(
        features=cat[0].astype(np.float32), hip=cat[1].astype(np.float32), contacts=cat[2].astype(np.uint8),
        root_pos=cat[3].astype(np.float32), root_yaw=cat[4].astype(np.float32), floor=floor,
        clip_start=clip_start, windows=windows, test=test, sources=kept, skeleton=motions[0].skeleton,
        profile=profile.name, config=config, stats=stats, skipped=skipped,
    )
    if root is not None:
        save_cached(root, {name: getattr(ds, name) for name in _ARRAYS}, {
            "sources": [dataclasses.asdict(s) for s in ds.sources], "skeleton": skeleton_to_json(ds.skeleton),
            "profile": ds.profile, "config": dataclasses.asdict(ds.config), "stats": ds.stats.to_json(),
            "skipped": ds.skipped})
    return ds


_ARRAYS = ("features", "hip", "contacts", "root_pos", "root_yaw", "floor", "clip_start", "windows", "test")


def _from_cache(root: Path) -> WindowDataset:
    arrays, meta = load_cached(root, _ARRAYS)
    return WindowDataset(
        **arrays, sources=[ClipSource(**s) for s in meta["sources"]],
        skeleton=skeleton_from_json(meta["skeleton"], np.float64), profile=meta["profile"],
        config=DatasetConfig(**meta["config"]), stats=NormStats.from_json(meta["stats"]), skipped=meta["skipped"],
    )


