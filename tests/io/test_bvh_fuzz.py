"""Seeded mutations of real files: the reader raises BvhError or returns a valid, finite motion."""

import gzip
import re

import numpy as np
from helpers import fixture_clips

from jaxcontact import BvhError, parse_bvh

GARBAGE = ["{", "}", "nan", "-inf", "1e400", "JOINT", "ROOT", "End", "Site", "OFFSET", "CHANNELS", "MOTION",
           "Frames:", "Frame", "Time:", "x", "-", ".", "3", "0", "Xrotation", "Wposition", "\x00", "é", "1_0"]


def base_texts(frames=10):
    texts = []
    for p in fixture_clips():
        data = p.read_bytes()
        text = gzip.decompress(data).decode() if data[:2] == b"\x1f\x8b" else data.decode()
        head, body = text.split("Frame Time:")
        ft, *rows = body.split("\n")
        rows = [r for r in rows if r.strip()][:frames]
        head = re.sub(r"Frames:\s*\d+", f"Frames: {len(rows)}", head)
        texts.append(head + "Frame Time:" + ft + "\n" + "\n".join(rows) + "\n")
    return texts


def mutate(text, rng):
    kind = rng.integers(7)
    if kind == 0:  # truncate anywhere
        return kind, text[: rng.integers(len(text))].encode()
    if kind in (1, 2, 3):  # delete, duplicate or replace a token
        toks = re.split(r"(\s+)", text)
        idx = [i for i, t in enumerate(toks) if t and not t.isspace()]
        i = idx[rng.integers(len(idx))]
        if kind == 1:
            toks[i] = ""
        elif kind == 2:
            toks[i] = toks[i] + " " + toks[i]
        else:
            toks[i] = GARBAGE[rng.integers(len(GARBAGE))]
        return kind, "".join(toks).encode()
    if kind == 4:  # flip random bytes
        b = bytearray(text.encode())
        for _ in range(rng.integers(1, 4)):
            b[rng.integers(len(b))] = rng.integers(256)
        return kind, bytes(b)
    if kind == 5:  # delete or duplicate a line
        lines = text.split("\n")
        i = rng.integers(len(lines))
        lines[i : i + 1] = [] if rng.integers(2) else [lines[i], lines[i]]
        return kind, "\n".join(lines).encode()
    gz = bytearray(gzip.compress(text.encode(), mtime=0))  # damaged gzip container
    if rng.integers(2):
        return kind, bytes(gz[: rng.integers(len(gz))])
    gz[rng.integers(10, len(gz))] ^= 1 << rng.integers(8)
    return kind, bytes(gz)


def test_fuzz_mutations():
    rng = np.random.default_rng(20261213)
    texts = base_texts()
    assert len(texts) >= 5
    n_cases, outcomes = 6000, {"error": 0, "valid": 0}
    kinds = np.zeros(7, int)
    for case in range(n_cases):
        kind, data = mutate(texts[case % len(texts)], rng)
        kinds[kind] += 1
        try:
            m = parse_bvh(data, source=f"fuzz-case-{case}")
        except BvhError as e:
            assert f"fuzz-case-{case}" in str(e)
            outcomes["error"] += 1
            continue
        except Exception as e:  # pragma: no cover - the failure being tested for
            raise AssertionError(f"case {case} (mutation {kind}) raised {type(e).__name__}: {e}") from e
        outcomes["valid"] += 1
        assert np.all(np.isfinite(m.rotations)) and np.all(np.isfinite(m.translations))
        np.testing.assert_allclose(np.linalg.norm(m.rotations, axis=-1), 1, atol=1e-9)
        assert m.frame_time > 0 and m.num_frames >= 1
    assert kinds.min() > 600
    assert outcomes["error"] > 500 and outcomes["valid"] > 50, outcomes
