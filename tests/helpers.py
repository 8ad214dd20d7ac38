"""Shared test helpers: where the data is, and comparisons of pytrees of arrays."""

import contextlib
import os
from pathlib import Path

import jax
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CLIPS = ROOT / "jaxcontact" / "data" / "clips"
MOCAP = Path(os.environ.get("JAXCONTACT_MOCAP", ROOT.parent / "shared" / "mocap"))


def shared_files(pattern="**/*.bvh*"):
    """All shared BVH files matching ``pattern`` (empty when the shared folder is absent)."""
    if not MOCAP.is_dir():
        return []
    return sorted(p for p in MOCAP.glob(pattern) if p.name.endswith((".bvh", ".bvh.gz")))


def sample_files(files, k, seed=0):
    """``k`` of ``files`` chosen with a fixed seed (the suite checks a sample; scripts check them all)."""
    files = list(files)
    if len(files) <= k:
        return files
    idx = np.random.default_rng(seed).choice(len(files), size=k, replace=False)
    return [files[i] for i in sorted(idx)]


def fixture_clips():
    return sorted(p for p in CLIPS.iterdir() if p.name.endswith((".bvh", ".bvh.gz")))


def fresh_params(template, seed=0, spread=0.0):
    """Freshly initialised parameters with the shapes of ``template`` (a pytree of ShapeDtypeStructs, e.g. from
    ``jax.eval_shape``), without running the network: kernels LeCun-normal (std 1/√fan-in), biases 0, norm
    scales and graph edge weights 1, other leaves (learned tokens) N(0, 0.02²); what the Flax initialisers give,
    in a fraction of a second (the generator's own init takes 10-16 s on CPU, op by op or compiled).
    ``spread`` > 0 adds N(0, spread²) to the biases, scales and edge weights, so that no leaf is a constant
    and a parameter put in the wrong place changes the output (what weight-conversion tests need)."""
    rng = np.random.default_rng(seed)

    def leaf(path, t):
        name = str(getattr(path[-1], "key", path[-1]))
        if name == "kernel":
            fan_in = int(np.prod(t.shape[:-1]))
            return (rng.standard_normal(t.shape) / np.sqrt(fan_in)).astype(t.dtype)
        noise = spread * rng.standard_normal(t.shape) if spread else 0.0
        if name == "bias":
            return (np.zeros(t.shape) + noise).astype(t.dtype)
        if name in ("scale", "edge_importance"):
            return (np.ones(t.shape) + noise).astype(t.dtype)
        return (0.02 * rng.standard_normal(t.shape)).astype(t.dtype)

    return jax.tree_util.tree_map_with_path(leaf, template)


def tree_allclose(a, b, *, rtol=0.0, atol=0.0, equal_nan=False):
    """Assert that two pytrees have the same structure and leaves equal within ``atol + rtol·|b|``
    (exactly equal by default), reporting the first leaf path and its largest difference."""
    la, ta = jax.tree_util.tree_flatten_with_path(a)
    lb, tb = jax.tree_util.tree_flatten_with_path(b)
    assert ta == tb, f"different structures:\n{ta}\n{tb}"
    for (path, x), (_, y) in zip(la, lb):
        x, y = np.asarray(x), np.asarray(y)
        assert x.shape == y.shape, f"{jax.tree_util.keystr(path)}: shapes {x.shape} and {y.shape}"
        if not np.allclose(x, y, rtol=rtol, atol=atol, equal_nan=equal_nan):
            d = np.abs(x.astype(np.float64) - y.astype(np.float64))
            raise AssertionError(f"{jax.tree_util.keystr(path)}: max difference {np.nanmax(d):.3g} "
                                 f"(atol {atol}, rtol {rtol})")


def reference_30fps_cm(path):
    """Global positions from the file text (the independent reader) at 30 fps in cm, and the joint names."""
    import bvh_reference

    from jaxcontact import load_bvh
    from jaxcontact.core.profiles import detect_profile

    text = bvh_reference.read_text(path)
    names, _, _, _, _, frame_time = bvh_reference.parse(text)
    gp = bvh_reference.fk(text)
    step = int(round(1 / frame_time / 30))
    scale = detect_profile(load_bvh(path).skeleton).scale
    return names, gp[::step] * scale


@contextlib.contextmanager
def count_compiles():
    """Count XLA compilations inside the block (a listener on JAX's public monitoring events):
    ``with count_compiles() as n: ...`` then ``n[0]``."""
    box = [0]

    def listener(name, duration, **kwargs):
        if name == "/jax/core/compile/backend_compile_duration":
            box[0] += 1

    jax.monitoring.register_event_duration_secs_listener(listener)
    try:
        yield box
    finally:
        jax.monitoring.unregister_event_duration_listener(listener)
