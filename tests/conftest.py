import os
import shutil
import tempfile

# The suite spends most of its time compiling XLA programs, most of them small. For the tests XLA compiles
# with LLVM's optimisation level 0 and its element-wise IR emitters instead of the MLIR fusion emitters: the
# same computation (fused a little differently), results that differ from the defaults' by float32 rounding
# (about 5e-7 relative on the bundled generator's output). On a 2-core machine the suite took 12 m 22 s with
# XLA's defaults, 8 m 51 s with LLVM's level 0 alone and 5 m 05 s with both; the emitters save most on the
# many small and middling programs, where the fusion emitters' fixed cost per fusion dominates. Processes the
# tests start inherit the flags. A flag already in XLA_FLAGS is left as given; JAXCONTACT_TEST_OPTIMIZE=1
# keeps XLA's defaults. Set before anything starts a JAX backend.
TEST_XLA_FLAGS = {"--xla_backend_optimization_level": "0", "--xla_llvm_disable_expensive_passes": "true",
                  "--xla_cpu_use_fusion_emitters": "false"}
if os.environ.get("JAXCONTACT_TEST_OPTIMIZE") != "1":
    _given = os.environ.get("XLA_FLAGS", "")
    os.environ["XLA_FLAGS"] = " ".join(filter(None, [_given] + [f"{k}={v}" for k, v in TEST_XLA_FLAGS.items()
                                                               if k not in _given]))

# One persistent compilation cache for the whole run, empty at its start: the xdist workers and the processes
# the tests start share what any of them compiled (the same f_δ training step in four processes, the bundled
# manifold's programs in both workers). The controller creates it before the workers start and removes it
# at the end. The command line, run in-process, points JAX at the same folder.
if "JAXCONTACT_TEST_XLA_CACHE" not in os.environ:
    os.environ["JAXCONTACT_TEST_XLA_CACHE"] = tempfile.mkdtemp(prefix="jaxcontact-test-xla-")
    os.environ["JAXCONTACT_TEST_XLA_CACHE_OWNER"] = str(os.getpid())
os.environ["JAXCONTACT_COMPILATION_CACHE"] = os.environ["JAXCONTACT_TEST_XLA_CACHE"]

import jax  # noqa: E402
import pytest  # noqa: E402

from helpers import MOCAP  # noqa: E402

jax.config.update("jax_compilation_cache_dir", os.environ["JAXCONTACT_TEST_XLA_CACHE"])
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def pytest_unconfigure(config):
    if os.environ.get("JAXCONTACT_TEST_XLA_CACHE_OWNER") == str(os.getpid()):
        shutil.rmtree(os.environ["JAXCONTACT_TEST_XLA_CACHE"], ignore_errors=True)


# The modules with the longest tests (most of their time is compiling), longest first. They are run first so
# that the two xdist workers end together: collected in path order, tests/transfer/ came last and kept one
# worker busy for a minute after the other had finished.
HEAVY_FIRST = ["cli/test_cli_transfer.py", "transfer/test_transfer.py", "test_readme.py", "cli/test_cli_models.py",
               "cli/test_cli_demo.py", "test_bundled_models.py", "transfer/test_dials.py", "manifold/test_manifold.py",
               "torch/test_parity.py", "torch/test_transfer_parity.py", "training/test_training.py",
               "representation/test_reconstruct.py", "cli/test_cli_control.py", "control/test_feet.py", "test_pipeline.py"]


def _heavy_rank(item):
    path = item.nodeid.split("::")[0].removeprefix("tests/")
    return HEAVY_FIRST.index(path) if path in HEAVY_FIRST else len(HEAVY_FIRST)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "mocap" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.shared)
        # each module's tests on one xdist worker (``--dist loadgroup``; a module may name its own group): its
        # module fixtures are built, and the programs its tests share compiled, once, not once in each worker
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
    items.sort(key=_heavy_rank)  # stable: the order inside a module is kept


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


@pytest.fixture(autouse=True)
def _no_kept_programs():
    """The command line, run in-process, keeps the contact edit's programs on disk
    (:mod:`jaxcontact.core.exported`); the tests after it call the library as a user's script does."""
    yield
    from jaxcontact.core import exported

    exported.keep_in(None)
