"""Programs kept on disk between processes (``jaxcontact.core.exported``): the values of the plain call, no
tracing where a kept program fits (a new process is stood in for by emptying the in-memory tables and JAX's
caches), a new program for a new shape or static argument, and an unreadable file exported again."""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxcontact.core import exported

TRACES = []


class State(NamedTuple):
    x: jax.Array
    n: jax.Array


@partial(jax.jit, static_argnames=("steps", "mode"))
def solve(params, state, rate, *, steps, mode):
    TRACES.append((steps, mode))  # runs only while tracing

    def body(_, s):
        g = jnp.tanh(params["w"] @ s.x) if mode == "tanh" else params["w"] @ s.x
        return State(s.x - rate * g, s.n + 1)

    return jax.lax.fori_loop(0, steps, body, state), jnp.linalg.solve(params["w"], state.x)


def _new_process():
    exported._RUNNERS.clear()
    jax.clear_caches()


@pytest.fixture
def kept(tmp_path):
    exported.keep_in(tmp_path)
    _new_process()
    yield tmp_path / exported.SUBFOLDER
    exported.keep_in(None)


def _args(n=3):
    rng = np.random.default_rng(0)
    w = (np.eye(n) + 0.1 * rng.standard_normal((n, n))).astype(np.float32)
    return {"w": w}, State(jnp.asarray(rng.standard_normal(n), jnp.float32), jnp.zeros((), jnp.int32)), 0.1


def test_a_kept_program_gives_the_plain_values_and_is_not_traced_again(kept):
    params, state, rate = _args()
    TRACES.clear()
    want = solve(params, state, rate, steps=5, mode="tanh")  # the plain call; its own trace
    got = exported.call(solve, params, state, rate, static={"steps": 5, "mode": "tanh"})
    assert isinstance(got[0], State) and int(got[0].n) == 5
    for a, b in zip(jax.tree_util.tree_leaves(got), jax.tree_util.tree_leaves(want)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    files = list(kept.iterdir())
    assert len(files) == 1 and files[0].name.startswith("solve-")
    # a solve's state fed back, as the contact edit's chunks are: the same program
    again = exported.call(solve, params, got[0], rate, static={"steps": 5, "mode": "tanh"})
    assert int(again[0].n) == 10 and len(list(kept.iterdir())) == 1
    _new_process()
    TRACES.clear()
    other = exported.call(solve, params, state, rate, static={"steps": 5, "mode": "tanh"})
    assert TRACES == []  # found on disk: solve was not traced
    np.testing.assert_array_equal(np.asarray(other[0].x), np.asarray(want[0].x))
    # another static argument, another shape: traced, kept beside
    exported.call(solve, params, state, rate, static={"steps": 5, "mode": "linear"})
    exported.call(solve, *_args(4), static={"steps": 5, "mode": "tanh"})
    assert TRACES == [(5, "linear"), (5, "tanh")] and len(list(kept.iterdir())) == 3


def test_an_unreadable_file_is_exported_again(kept):
    params, state, rate = _args()
    want = exported.call(solve, params, state, rate, static={"steps": 2, "mode": "tanh"})
    (path,) = kept.iterdir()
    path.write_bytes(path.read_bytes()[:100])  # cut short
    _new_process()
    TRACES.clear()
    got = exported.call(solve, params, state, rate, static={"steps": 2, "mode": "tanh"})
    assert TRACES == [(2, "tanh")]
    np.testing.assert_array_equal(np.asarray(got[0].x), np.asarray(want[0].x))
    _new_process()
    TRACES.clear()
    exported.call(solve, params, state, rate, static={"steps": 2, "mode": "tanh"})
    assert TRACES == []  # written whole again


def test_nothing_is_kept_without_a_folder(tmp_path):
    exported.keep_in(None)
    _new_process()
    params, state, rate = _args()
    TRACES.clear()
    exported.call(solve, params, state, rate, static={"steps": 2, "mode": "tanh"})
    exported.call(solve, params, state, rate, static={"steps": 2, "mode": "tanh"})
    assert TRACES == [(2, "tanh")] and exported.kept_folder() is None  # the plain jit's own cache
