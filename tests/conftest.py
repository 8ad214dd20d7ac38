import os

import jax
import pytest
from helpers import MOCAP

# the command line turns on JAX's persistent compilation cache; tests that run it in-process must not
# change the configuration of the process (the test of the cache sets its own folder)
os.environ.setdefault("JAXCONTACT_COMPILATION_CACHE", "off")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "mocap" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.shared)


@pytest.fixture(scope="session")
def mocap():
    """The shared motion-capture folder; without it the test skips, or fails when
    ``JAXCONTACT_REQUIRE_MOCAP=1`` (as in CI)."""
    if not MOCAP.is_dir():
        msg = f"shared motion capture not found at {MOCAP} (set JAXCONTACT_MOCAP)"
        if os.environ.get("JAXCONTACT_REQUIRE_MOCAP") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return MOCAP


@pytest.fixture
def x64():
    with jax.enable_x64(True):
        yield
