import os
from pathlib import Path

import jax
import pytest

ROOT = Path(__file__).resolve().parents[1]
CLIPS = ROOT / "jaxcontact" / "data" / "clips"
MOCAP = Path(os.environ.get("JAXCONTACT_MOCAP", ROOT.parent / "shared" / "mocap"))


def shared_files(pattern="**/*.bvh*"):
    """All shared BVH files matching ``pattern`` (empty when the shared folder is absent)."""
    if not MOCAP.is_dir():
        return []
    return sorted(p for p in MOCAP.glob(pattern) if p.name.endswith((".bvh", ".bvh.gz")))


@pytest.fixture
def mocap():
    if not MOCAP.is_dir():
        pytest.skip(f"shared motion capture not found at {MOCAP} (set JAXCONTACT_MOCAP)")
    return MOCAP


@pytest.fixture
def x64():
    with jax.enable_x64(True):
        yield


def fixture_clips():
    return sorted(p for p in CLIPS.iterdir() if p.name.endswith((".bvh", ".bvh.gz")))
