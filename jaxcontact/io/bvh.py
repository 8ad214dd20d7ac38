"""BVH reading and writing (numpy, float64).

``load_bvh`` reads ``.bvh`` and ``.bvh.gz`` files into a :class:`Motion`; ``save_bvh`` writes one back
with each joint's original channel layout and full float precision (shortest round-trip ``repr``).
Euler angles are intrinsic in each joint's own channel order (see :mod:`jaxcontact.rotations`).
Every malformed input raises :class:`BvhError` naming the file, the line and what was expected.
"""

from __future__ import annotations

import gzip
import math
import re
import zlib
from pathlib import Path

import numpy as np

from ..core import rotations as rot
from ..core.motion import POSITION_CHANNELS, ROTATION_CHANNELS, Motion
from ..core.skeleton import Skeleton
from .storage import atomic_write

__all__ = ["BvhError", "load_bvh", "save_bvh", "parse_bvh", "format_bvh"]

_CANONICAL = {c.lower(): c for c in POSITION_CHANNELS + ROTATION_CHANNELS}
_KEYWORDS = {"hierarchy", "root", "joint", "end", "site", "offset", "channels", "motion", "{", "}"}
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z")
_NOT_NUMERIC = re.compile(r"[^0-9eE+\-.\s]")


class BvhError(ValueError):
    """A BVH file that cannot be read: the message names the file, the line and what was expected."""

    def __init__(self, source: str, line: int | None, message: str):
        where = f"{source}, line {line}" if line is not None else str(source)
        super().__init__(f"{where}: {message}")
        self.source = source
        self.line = line


# ----------------------------------------------------------------------------------- reading


class _Tokens:
    def __init__(self, lines, source):
        self.toks = [(t, n + 1) for n, line in enumerate(lines) for t in line.split()]
        self.pos = 0
        self.source = source
        self.last_line = len(lines)

    def error(self, message, line=None):
        if line is None:
            line = self.toks[self.pos][1] if self.pos < len(self.toks) else self.last_line
        return BvhError(self.source, line, message)

    def peek(self):
        return self.toks[self.pos][0] if self.pos < len(self.toks) else None

    def next(self, expected):
        if self.pos >= len(self.toks):
            raise self.error(f"unexpected end of file, expected {expected}")
        tok, line = self.toks[self.pos]
        self.pos += 1
        return tok, line

    def expect(self, word):
        tok, line = self.next(repr(word))
        if tok.lower() != word.lower():
            raise BvhError(self.source, line, f"expected {word!r}, found {tok!r}")
        return line

    def number(self, what):
        tok, line = self.next(what)
        if not _NUMBER.match(tok):
            raise BvhError(self.source, line, f"expected {what} (a finite number), found {tok!r}")
        value = float(tok)
        if not math.isfinite(value):
            raise BvhError(self.source, line, f"{what} is not finite: {tok!r}")
        return value

    def name(self, what):
        tok, line = self.next(what)
        if tok.lower() in _KEYWORDS:
            raise BvhError(self.source, line, f"expected {what}, found the keyword {tok!r}")
        return tok, line


def _parse_hierarchy(tk: _Tokens):
    tk.expect("HIERARCHY")
    tk.expect("ROOT")
    names, parents, offsets, channels, ends = [], [], [], [], []
    name_lines = {}

    def open_joint(parent):
        name, line = tk.name("a joint name")
        if name in name_lines:
            raise BvhError(tk.source, line, f"duplicate joint name {name!r} (first on line {name_lines[name]})")
        name_lines[name] = line
        names.append(name)
        parents.append(parent)
        offsets.append(None)
        channels.append(None)
        tk.expect("{")
        return len(names) - 1, line

    stack = [open_joint(-1)]
    while stack:
        j, jline = stack[-1]
        if tk.peek() is None:
            raise tk.error(
                f"MOTION reached while joint {names[j]!r} (line {jline}) is still open: unbalanced braces, missing '}}'"
            )
        tok, line = tk.next(f"OFFSET, CHANNELS, JOINT, End Site or '}}' in joint {names[j]!r}")
        key = tok.lower()
        if key == "offset":
            if offsets[j] is not None:
                raise BvhError(tk.source, line, f"second OFFSET in joint {names[j]!r}")
            offsets[j] = tuple(tk.number(f"OFFSET {a} of joint {names[j]!r}") for a in "xyz")
        elif key == "channels":
            if channels[j] is not None:
                raise BvhError(tk.source, line, f"second CHANNELS in joint {names[j]!r}")
            count_tok, cline = tk.next("the number of channels")
            if not count_tok.isdigit():
                raise BvhError(tk.source, cline, f"expected a channel count, found {count_tok!r}")
            n = int(count_tok)
            chans = []
            while len(chans) < n:
                ctok, cl = tk.next(f"{n} channel names for joint {names[j]!r}")
                canon = _CANONICAL.get(ctok.lower())
                if canon is None:
                    if ctok.lower() in _KEYWORDS or _NUMBER.match(ctok):
                        raise BvhError(
                            tk.source, cl,
                            f"CHANNELS of joint {names[j]!r} declares {n} channels but lists {len(chans)}",
                        )
                    raise BvhError(tk.source, cl, f"unknown channel name {ctok!r} in joint {names[j]!r}")
                if canon in chans:
                    raise BvhError(tk.source, cl, f"channel {canon} repeated in joint {names[j]!r}")
                chans.append(canon)
            extra = tk.peek()
            if extra is not None and extra.lower() in _CANONICAL and tk.toks[tk.pos][1] == cline:
                raise BvhError(tk.source, cline, f"CHANNELS of joint {names[j]!r} declares {n} channels but lists more")
            npos = sum(c in POSITION_CHANNELS for c in chans)
            nrot = sum(c in ROTATION_CHANNELS for c in chans)
            if npos not in (0, 3) or nrot not in (0, 3):
                raise BvhError(
                    tk.source, cline,
                    f"unsupported channel layout {chans} in joint {names[j]!r}: "
                    "expected 0 or 3 position and 0 or 3 rotation channels",
                )
            channels[j] = tuple(chans)
        elif key == "joint":
            stack.append(open_joint(j))
        elif key == "end":
            tk.expect("Site")
            tk.expect("{")
            tk.expect("OFFSET")
            off = tuple(tk.number(f"End Site OFFSET {a} of joint {names[j]!r}") for a in "xyz")
            tk.expect("}")
            ends.append((j, off))
        elif key == "}":
            if offsets[j] is None:
                raise BvhError(tk.source, line, f"joint {names[j]!r} (line {jline}) has no OFFSET")
            if channels[j] is None:
                raise BvhError(tk.source, line, f"joint {names[j]!r} (line {jline}) has no CHANNELS")
            stack.pop()
        elif key == "root":
            raise BvhError(tk.source, line, "a second ROOT inside a joint: unbalanced braces")
        elif key == "motion":
            raise BvhError(tk.source, line, f"MOTION before joint {names[j]!r} was closed: unbalanced braces")
        else:
            raise BvhError(
                tk.source, line, f"expected OFFSET, CHANNELS, JOINT, End Site or '}}' in joint {names[j]!r}, found {tok!r}"
            )
    nxt = tk.peek()
    if nxt is not None and nxt.lower() == "root":
        raise BvhError(tk.source, tk.toks[tk.pos][1], "files with more than one ROOT are not supported")
    if nxt is not None and nxt == "}":
        raise BvhError(tk.source, tk.toks[tk.pos][1], "unbalanced braces: '}' after the root joint was closed")
    skel = Skeleton(tuple(names), tuple(parents), np.asarray(offsets, dtype=np.float64), tuple(ends))
    return skel, tuple(channels)


def _decode(data: bytes, source: str) -> str:
    if data[:2] == b"\x1f\x8b":
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as e:
            raise BvhError(source, None, f"corrupt or truncated gzip data ({e})") from None
    if not data.strip():
        raise BvhError(source, 1, "empty file, expected 'HIERARCHY'")
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise BvhError(source, line, "binary data (NUL byte): not a BVH text file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise BvhError(source, line, f"invalid UTF-8 byte at offset {e.start}: not a BVH text file") from None


def parse_bvh(text: str | bytes, source: str = "<string>") -> Motion:
    """Parse BVH text (or the bytes of a ``.bvh`` / ``.bvh.gz`` file) into a :class:`Motion`.
    ``source`` names the input in error messages."""
    if isinstance(text, (bytes, bytearray)):
        text = _decode(bytes(text), source)
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    motion_idx = next((i for i, ln in enumerate(lines) if ln.strip().upper() == "MOTION"), None)
    if motion_idx is None:
        first = lines[0].split()[0] if lines and lines[0].split() else ""
        if first.upper() != "HIERARCHY":
            raise BvhError(source, 1, f"expected 'HIERARCHY', found {first!r}: not a BVH file")
        raise BvhError(source, len(lines), "no MOTION section (truncated header?)")
    tk = _Tokens(lines[:motion_idx], source)
    tk.last_line = motion_idx + 1
    skel, channels = _parse_hierarchy(tk)
    if tk.peek() is not None:
        tok, line = tk.toks[tk.pos]
        raise BvhError(source, line, f"expected MOTION after the hierarchy, found {tok!r}")

    # "Frames: N" and "Frame Time: t"
    header_lines, i = [], motion_idx + 1
    while i < len(lines) and len([ln for ln in header_lines if ln.strip()]) < 3:
        header_lines.append(lines[i])
        i += 1
    hdr = _Tokens(header_lines, source)
    hdr.toks = [(t, n + motion_idx + 1) for t, n in hdr.toks][:5]
    hdr.last_line = len(lines)
    hdr.expect("Frames:")
    ftok, fline = hdr.next("the frame count")
    if not ftok.isdigit() or int(ftok) < 1:
        raise BvhError(source, fline, f"expected a positive integer frame count, found {ftok!r}")
    n_frames = int(ftok)
    hdr.expect("Frame")
    hdr.expect("Time:")
    ttok, tline = hdr.next("the frame time")
    if not _NUMBER.match(ttok) or not float(ttok) > 0 or not math.isfinite(float(ttok)):
        raise BvhError(source, tline, f"expected a positive frame time in seconds, found {ttok!r}")
    frame_time = float(ttok)
    if hdr.pos < len(hdr.toks) and hdr.toks[hdr.pos][1] == tline:
        raise BvhError(source, tline, f"unexpected {hdr.toks[hdr.pos][0]!r} after the frame time")

    data_start = tline  # 0-based index of the first data line
    n_channels = sum(len(c) for c in channels)
    rows, row_lines = [], []
    for i in range(data_start, len(lines)):
        toks = lines[i].split()
        if not toks:
            continue
        if len(toks) != n_channels:
            raise BvhError(
                source, i + 1,
                f"frame {len(rows)} has {len(toks)} values, expected {n_channels} (one per channel)",
            )
        rows.append(toks)
        row_lines.append(i + 1)
        if len(rows) > n_frames:
            raise BvhError(source, i + 1, f"more frame lines than 'Frames: {n_frames}' (line {fline})")
    if len(rows) != n_frames:
        raise BvhError(
            source, len(lines),
            f"'Frames: {n_frames}' (line {fline}) but the file has {len(rows)} frame lines (truncated?)",
        )
    values = _to_floats(rows, row_lines, source)
    return _assemble(skel, channels, values, frame_time)


def _to_floats(rows, row_lines, source):
    def locate(bad):
        for toks, ln in zip(rows, row_lines):
            for t in toks:
                if bad(t):
                    low = t.lower().lstrip("+-")
                    if low in ("nan", "inf", "infinity"):
                        return BvhError(source, ln, f"non-finite value {t!r}")
                    return BvhError(source, ln, f"expected a number, found {t!r}")
        return None

    body = " ".join(" ".join(t) for t in rows)
    if _NOT_NUMERIC.search(body):
        raise locate(lambda t: not _NUMBER.match(t)) or BvhError(source, None, "non-numeric data")
    try:
        values = np.array(rows, dtype=np.float64)
    except ValueError:
        raise locate(lambda t: not _NUMBER.match(t)) or BvhError(source, None, "non-numeric data") from None
    if not np.all(np.isfinite(values)):
        f, c = np.argwhere(~np.isfinite(values))[0]
        raise BvhError(source, row_lines[f], f"value {rows[f][c]!r} overflows to a non-finite number")
    return values


def _assemble(skel, channels, values, frame_time):
    F, J = values.shape[0], len(skel.names)
    rotations = np.zeros((F, J, 4))
    rotations[..., 0] = 1.0
    translations = np.broadcast_to(np.asarray(skel.offsets), (F, J, 3)).copy()
    col = 0
    for j, chans in enumerate(channels):
        cols = {c: col + k for k, c in enumerate(chans)}
        col += len(chans)
        rc = [c for c in chans if c in ROTATION_CHANNELS]
        if rc:
            order = "".join(c[0] for c in rc)
            rotations[:, j] = rot.np_from_euler(np.deg2rad(values[:, [cols[c] for c in rc]]), order)
        if any(c in POSITION_CHANNELS for c in chans):
            translations[:, j] = values[:, [cols[c] for c in POSITION_CHANNELS]]
    return Motion(skel, rotations, translations, frame_time, tuple(channels))


def load_bvh(path) -> Motion:
    """Read a ``.bvh`` or ``.bvh.gz`` file (gzip is detected from the content)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise BvhError(str(path), None, f"cannot read file: {e.strerror or e}") from None
    return parse_bvh(data, source=str(path))


# ----------------------------------------------------------------------------------- writing


def _fmt(x: float) -> str:
    return repr(float(x))


def format_bvh(motion: Motion) -> str:
    """The BVH text of a motion, keeping each joint's channel layout, at full float precision."""
    skel = motion.skeleton
    rotations = np.asarray(motion.rotations, dtype=np.float64)
    translations = np.asarray(motion.translations, dtype=np.float64)
    offsets = np.asarray(skel.offsets, dtype=np.float64)
    F, J = rotations.shape[:2]
    bad = motion.non_finite()
    if bad:
        raise ValueError(f"cannot save: {bad}")
    children = {j: [] for j in range(J)}
    for j, p in enumerate(skel.parents):
        if p >= 0:
            children[p].append(j)
    # a BVH file lists joints depth first; the frame values follow that order
    dfs, todo = [], [0]
    while todo:
        j = todo.pop()
        dfs.append(j)
        todo.extend(reversed(children[j]))
    cols = []
    for j in dfs:
        chans = motion.channels[j]
        rc = [c for c in chans if c in ROTATION_CHANNELS]
        if not rc:
            d = np.abs(rot.np_to_euler(rotations[:, j], "XYZ")).max(initial=0.0)
            if d > 1e-9:
                raise ValueError(f"joint {skel.names[j]!r} has no rotation channels but rotates; cannot save")
            euler = None
        else:
            euler = np.rad2deg(rot.np_to_euler(rotations[:, j], "".join(c[0] for c in rc)))
        if not any(c in POSITION_CHANNELS for c in chans):
            d = np.abs(translations[:, j] - offsets[j]).max(initial=0.0)
            if d > 1e-9 * max(1.0, np.abs(offsets[j]).max()):
                raise ValueError(
                    f"joint {skel.names[j]!r} has no position channels but its translation differs from its "
                    f"OFFSET by {d:g}; cannot save without losing data"
                )
        for c in chans:
            if c in POSITION_CHANNELS:
                cols.append(translations[:, j, "XYZ".index(c[0])])
            else:
                cols.append(euler[:, rc.index(c)])
    data = np.stack(cols, axis=1) if cols else np.zeros((F, 0))

    out = ["HIERARCHY"]
    ends = {}
    for j, off in skel.end_sites:
        ends.setdefault(j, []).append(off)

    def emit(j, depth):
        ind = "\t" * depth
        out.append(f"{ind}{'ROOT' if skel.parents[j] < 0 else 'JOINT'} {skel.names[j]}")
        out.append(f"{ind}{{")
        out.append(f"{ind}\tOFFSET {' '.join(_fmt(v) for v in offsets[j])}")
        chans = motion.channels[j]
        out.append(f"{ind}\tCHANNELS {len(chans)}{''.join(' ' + c for c in chans)}")
        for c in children[j]:
            emit(c, depth + 1)
        for off in ends.get(j, []):
            out.extend([f"{ind}\tEnd Site", f"{ind}\t{{", f"{ind}\t\tOFFSET {' '.join(_fmt(v) for v in off)}", f"{ind}\t}}"])
        out.append(f"{ind}}}")

    emit(0, 0)
    out += ["MOTION", f"Frames: {F}", f"Frame Time: {_fmt(motion.frame_time)}"]
    out += [" ".join(map(repr, row)) for row in data.tolist()]
    return "\n".join(out) + "\n"


def save_bvh(path, motion: Motion) -> None:
    """Write a motion to ``path`` (gzip-compressed when it ends in ``.gz``). The file is written to a
    temporary name in the same folder and renamed, so a failure never leaves a half-written file."""
    path = Path(path)
    data = format_bvh(motion).encode("utf-8")
    if path.name.endswith(".gz"):
        data = gzip.compress(data, mtime=0)
    atomic_write(path, data)
