"""Datasets: adapters for the shared motion-capture sets, a take-level split, fixed-length windows,
normalisation statistics and an on-disk cache.

Adapters turn a folder (or files) into :class:`ClipSource` records with style, content and take:

* **Bandai-Namco** (``bandai``): ``dataset-{1,2}_{content}_{style}_{take}.bvh[.gz]``; the static BVH root
  ``joint_Root`` is folded away and ``Hips`` is the root.
* **100STYLE** (``100style``): ``{Style}_{Content}.bvh`` with ``Frame_Cuts.csv`` (START/STOP at 60 fps) in the
  folder or its parent; 60 → 30 fps. Works on the full public dataset's folder layout and on the excerpt.
* **Xia/CMU** (``xia``): ``{style}_{content id}_{take}.bvh``, 120 → 30 fps, CMU units → cm; optionally
  reduced to Motion Puzzle's 21-joint subset (``joints="motion_puzzle"``).

:func:`build_dataset` encodes every clip (batched, one compiled function per length bucket), cuts
windows, splits by take (stratified by style and content, seeded) and computes statistics on the
training split only. Results are cached under :func:`cache_dir` keyed by a hash of the inputs and the
configuration; the data folders are never written to.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from .bvh import Motion, load_bvh
from .contacts import EPS_H, EPS_V, foot_contacts
from .features import encode, joint_index, prepare
from .profiles import MOTION_PUZZLE_CMU_JOINTS, get_profile
from .skeleton import Skeleton, bucket_size, pad_frames

__all__ = [
    "ClipSource",
    "DatasetConfig",
    "NormStats",
    "WindowDataset",
    "bandai_sources",
    "style100_sources",
    "xia_sources",
    "discover",
    "split_by_take",
    "build_dataset",
    "cache_dir",
    "mocap_dir",
]

CACHE_VERSION = "1"
DATASETS = ("bandai", "100style", "xia")
_PROFILE_OF = {"bandai": "bandai", "100style": "100style", "xia": "cmu"}
XIA_CONTENTS = {"01": "walk", "13": "run", "16": "jump", "18": "punch"}
STYLE100_CONTENTS = ("BR", "BW", "FR", "FW", "ID", "SR", "SW", "TR1", "TR2", "TR3")

_BANDAI = re.compile(r"^(dataset-\d+)_([^_]+)_([^_]+)_(\d+)\.bvh(\.gz)?$")
_XIA = re.compile(r"^([a-z]+)_(\d{2})_(\d+)\.bvh(\.gz)?$")
_STYLE100 = re.compile(r"^([A-Za-z0-9]+)_(" + "|".join(STYLE100_CONTENTS) + r")\.bvh(\.gz)?$")


def mocap_dir() -> Path:
    """The shared motion-capture folder: ``$JAXCONTACT_MOCAP`` or ``../shared/mocap`` from the working
    directory."""
    return Path(os.environ.get("JAXCONTACT_MOCAP", Path("..") / "shared" / "mocap"))


def cache_dir() -> Path:
    """``$JAXCONTACT_CACHE``, else ``$XDG_CACHE_HOME/jaxcontact``, else ``~/.cache/jaxcontact``."""
    if os.environ.get("JAXCONTACT_CACHE"):
        return Path(os.environ["JAXCONTACT_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jaxcontact"


@dataclasses.dataclass(frozen=True)
class ClipSource:
    """One take of one dataset.

    Attributes:
        path: the BVH file.
        dataset: ``bandai``, ``100style`` or ``xia``.
        style, content: labels.
        take: a take identifier, unique within the dataset.
        start, stop: the usable frame range at the file's own rate (``stop`` exclusive, None = end).
    """

    path: str
    dataset: str
    style: str
    content: str
    take: str
    start: int = 0
    stop: int | None = None

    @property
    def profile(self) -> str:
        return _PROFILE_OF[self.dataset]


def _files(folder: Path):
    return sorted(p for p in folder.rglob("*") if p.name.endswith((".bvh", ".bvh.gz")))


def bandai_sources(folder) -> list[ClipSource]:
    out = []
    for p in _files(Path(folder)):
        m = _BANDAI.match(p.name)
        if not m:
            continue
        ds, content, style, take = m.group(1), m.group(2), m.group(3), m.group(4)
        out.append(ClipSource(str(p), "bandai", style, content, f"{ds}_{content}_{style}_{take}"))
    return out


def _frame_cuts(folder: Path) -> dict:
    for cand in (folder / "Frame_Cuts.csv", folder.parent / "Frame_Cuts.csv"):
        if cand.is_file():
            with open(cand, newline="") as f:
                rows = list(csv.DictReader(f))
            return {r["STYLE_NAME"]: r for r in rows}
    return {}


def style100_sources(folder) -> list[ClipSource]:
    folder = Path(folder)
    out = []
    cuts_by_dir = {}
    for p in _files(folder):
        m = _STYLE100.match(p.name)
        if not m:
            continue
        style, content = m.group(1), m.group(2)
        cuts = cuts_by_dir.setdefault(p.parent, _frame_cuts(p.parent))
        start, stop = 0, None
        row = cuts.get(style)
        if row is not None:
            a, b = row.get(f"{content}_START", "N/A"), row.get(f"{content}_STOP", "N/A")
            if a not in ("N/A", "", None) and b not in ("N/A", "", None):
                start, stop = int(a), int(b)
        out.append(ClipSource(str(p), "100style", style, content, f"{style}_{content}", start, stop))
    return out


def xia_sources(folder) -> list[ClipSource]:
    out = []
    for p in _files(Path(folder)):
        m = _XIA.match(p.name)
        if not m:
            continue
        style, cid, take = m.group(1), m.group(2), m.group(3)
        content = XIA_CONTENTS.get(cid, f"c{cid}")
        out.append(ClipSource(str(p), "xia", style, content, f"{style}_{cid}_{take}"))
    return out


_ADAPTERS = {"bandai": bandai_sources, "100style": style100_sources, "xia": xia_sources}


def discover(paths: Iterable, dataset: str | None = None) -> list[ClipSource]:
    """Clip sources under the given folders or files. With ``dataset`` None each file is classified
    by its name; a folder with none that any adapter recognises is an error."""
    if dataset is not None and dataset not in DATASETS:
        raise ValueError(f"unknown dataset {dataset!r}; known: {DATASETS}")
    found: dict[str, ClipSource] = {}
    for raw in paths:
        path = Path(raw)
        if not path.exists():
            raise FileNotFoundError(f"{path}: no such file or folder")
        names = [dataset] if dataset else list(DATASETS)
        got = []
        for name in names:
            if path.is_dir():
                got += _ADAPTERS[name](path)
            else:
                got += [s for s in _ADAPTERS[name](path.parent) if Path(s.path) == path]
        if not got:
            raise ValueError(
                f"{path}: no clips recognised (expected Bandai 'dataset-N_content_style_take.bvh.gz', "
                f"100STYLE 'Style_Content.bvh' or Xia 'style_NN_take.bvh' names)"
            )
        for s in got:
            found.setdefault(s.path, s)
    return sorted(found.values(), key=lambda s: s.path)


# ----------------------------------------------------------------------------------- split


def split_by_take(sources: list[ClipSource], test_fraction: float = 0.1, seed: int = 0) -> np.ndarray:
    """``(C,)`` array, 1 for the held-out takes. Stratified by (style, content): every group gives
    ``test_fraction`` of its takes, the rounding remainders go to the groups with the largest
    fractional parts (seeded tie-break), and no group gives all of its takes."""
    rng = np.random.default_rng(seed)
    groups: dict = {}
    for i, s in enumerate(sources):
        groups.setdefault((s.dataset, s.style, s.content), []).append(i)
    keys = sorted(groups)
    want = {k: test_fraction * len(groups[k]) for k in keys}
    n_test = {k: int(math.floor(want[k])) for k in keys}
    remaining = int(round(test_fraction * len(sources))) - sum(n_test.values())
    order = sorted(keys, key=lambda k: (-(want[k] - n_test[k]), rng.random()))
    for k in order:
        if remaining <= 0:
            break
        if n_test[k] + 1 < len(groups[k]) and want[k] - n_test[k] > 0:
            n_test[k] += 1
            remaining -= 1
    test = np.zeros(len(sources), np.int8)
    for k in keys:
        members = sorted(groups[k], key=lambda i: sources[i].take)
        pick = rng.permutation(len(members))[: min(n_test[k], len(members) - 1)]
        test[[members[p] for p in pick]] = 1
    return test


def _split_flag(split: str) -> int:
    flags = {"train": 0, "test": 1, "val": 2}
    if split not in flags:
        raise ValueError(f"split must be one of {sorted(flags)} or 'all', got {split!r}")
    return flags[split]


# ----------------------------------------------------------------------------------- building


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
        return np.nonzero(self.test[self.windows[:, 0]] == _split_flag(split))[0]

    def clip_ids(self, split: str = "all") -> np.ndarray:
        if split == "all":
            return np.arange(self.num_clips)
        return np.nonzero(self.test == _split_flag(split))[0]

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


def _cache_key(sources, config, extra=()) -> str:
    h = hashlib.sha256()
    h.update(f"v{CACHE_VERSION}".encode())
    h.update(json.dumps(dataclasses.asdict(config), sort_keys=True).encode())
    for s in sources:
        st = os.stat(s.path)
        h.update(json.dumps([os.path.abspath(s.path), st.st_size, st.st_mtime_ns, s.start, s.stop,
                             s.style, s.content, s.take]).encode())
    for e in extra:
        h.update(str(e).encode())
    return h.hexdigest()[:24]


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
        enc = encode(gq, gp, idx, length=L)
        shifted = gp - np.asarray(enc.floor)[:, None, None, None] * np.array([0, 1, 0], np.float32)
        con = np.asarray(foot_contacts(shifted, idx.feet, config.eps_v, config.eps_h, length=L))
        enc = [np.asarray(a) for a in enc]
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
    key = _cache_key(sources, config)
    root = None if cache is False else Path(cache if cache is not None else cache_dir()) / "datasets" / key
    if root is not None and (root / "meta.json").is_file():
        return _load_cached(root)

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
        _save_cached(root, ds)
    return ds


_ARRAYS = ("features", "hip", "contacts", "root_pos", "root_yaw", "floor", "clip_start", "windows", "test")


def _save_cached(root: Path, ds: WindowDataset) -> None:
    root.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{root.name}.", dir=root.parent))
    try:
        for name in _ARRAYS:
            np.save(tmp / f"{name}.npy", getattr(ds, name))
        skel = ds.skeleton
        meta = {
            "version": CACHE_VERSION,
            "sources": [dataclasses.asdict(s) for s in ds.sources],
            "skeleton": {"names": list(skel.names), "parents": list(skel.parents),
                         "offsets": np.asarray(skel.offsets).tolist(),
                         "end_sites": [[j, list(o)] for j, o in skel.end_sites]},
            "profile": ds.profile,
            "config": dataclasses.asdict(ds.config),
            "stats": ds.stats.to_json(),
            "skipped": ds.skipped,
        }
        (tmp / "meta.json").write_text(json.dumps(meta))
        try:
            os.replace(tmp, root)
        except OSError:  # another process finished first: keep theirs
            shutil.rmtree(tmp, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _load_cached(root: Path) -> WindowDataset:
    meta = json.loads((root / "meta.json").read_text())
    arrays = {name: np.load(root / f"{name}.npy", mmap_mode="r") for name in _ARRAYS}
    sk = meta["skeleton"]
    skel = Skeleton(tuple(sk["names"]), tuple(sk["parents"]), np.asarray(sk["offsets"]),
                    tuple((j, tuple(o)) for j, o in sk["end_sites"]))
    return WindowDataset(
        **arrays, sources=[ClipSource(**s) for s in meta["sources"]], skeleton=skel, profile=meta["profile"],
        config=DatasetConfig(**meta["config"]), stats=NormStats.from_json(meta["stats"]), skipped=meta["skipped"],
    )
