"""Adapters that turn the shared motion-capture folders into :class:`ClipSource` records.

* **Bandai-Namco** (``bandai``): ``dataset-{1,2}_{content}_{style}_{take}.bvh[.gz]``; the static BVH root
  ``joint_Root`` is folded away and ``Hips`` is the root.
* **100STYLE** (``100style``): ``{Style}_{Content}.bvh`` with ``Frame_Cuts.csv`` (START/STOP at 60 fps) in the
  folder or its parent; 60 → 30 fps. Works on the full public dataset's folder layout and on the excerpt.
* **Xia/CMU** (``xia``): ``{style}_{content id}_{take}.bvh``, 120 → 30 fps, CMU units → cm; optionally
  reduced to Motion Puzzle's 21-joint subset (``joints="motion_puzzle"``).
"""

from __future__ import annotations

import csv
import dataclasses
import os
import re
from pathlib import Path
from typing import Iterable

__all__ = ["DATASETS", "ClipSource", "bandai_sources", "style100_sources", "xia_sources", "discover", "mocap_dir"]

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
    """Bandai-Namco clips under ``folder``: ``dataset-N_content_style_take.bvh[.gz]``."""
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
    """100STYLE clips under ``folder``: ``Style_Content.bvh``, cut to the START/STOP frames of ``Frame_Cuts.csv`` when present."""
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
    """Xia/CMU clips under ``folder``: ``style_NN_take.bvh`` (NN the content id)."""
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
