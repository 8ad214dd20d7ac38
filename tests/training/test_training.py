"""Training machinery: compile once, data-parallel equality, kill-and-resume, non-finite guard."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from jaxcontact.training import (
    NonFiniteLossError,
    TrainConfig,
    batch_indices,
    fit,
    learning_rate_schedule,
)

HELPER = Path(__file__).with_name("train_helper.py")


def run_helper(workdir, cache, steps, *extra, env=None, killed=False):
    cmd = [sys.executable, str(HELPER), str(workdir), str(cache), str(steps), *map(str, extra)]
    out = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, **(env or {})), timeout=300)
    if killed:
        assert out.returncode == -signal.SIGKILL, (out.returncode, out.stderr[-3000:])
    else:
        assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def metric_lines(workdir):
    return (Path(workdir) / "metrics.jsonl").read_text().splitlines()


def losses(workdir):
    return [json.loads(line)["loss"] for line in metric_lines(workdir)]


def params_of(path):
    d = np.load(path)
    return [d[k] for k in sorted(d.files, key=lambda k: int(k[4:]))]


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    """30 uninterrupted steps of the tiny f_δ (checkpoints every 5 steps), the reference of both tests."""
    tmp = tmp_path_factory.mktemp("full")
    info = run_helper(tmp / "w", tmp / "cache", 30, "--save", tmp / "p.npz")
    return tmp, info


# the tests of the 30-step reference run share one worker, so it runs once per session
@pytest.mark.xdist_group("full_run")
def test_a_killed_run_resumes_from_its_checkpoint(full_run, tmp_path):
    full_dir, full = full_run
    assert full["ran"] == list(range(1, 31)) and full["compiled"] == 1  # one compiled step for all 30
    cache = full_dir / "cache"
    # SIGKILL right after step 12: the checkpoint of step 10 is the last one written
    killed = run_helper(tmp_path / "w", cache, 30, "--die-at", 12, killed=True)
    assert killed["ran"] == list(range(1, 13))
    kept = sorted(int(d.name) for d in (tmp_path / "w" / "checkpoints").iterdir() if d.name.isdigit())
    assert kept[-1] == 10
    lines = metric_lines(tmp_path / "w")
    assert [json.loads(x)["step"] for x in lines] == list(range(1, 13))
    # mark the first logged line: a resume continues this file, a restart would write it anew
    first = json.loads(lines[0])
    first["marker"] = "written before the kill"
    (tmp_path / "w" / "metrics.jsonl").write_text("\n".join([json.dumps(first)] + lines[1:]) + "\n")
    resumed = run_helper(tmp_path / "w", cache, 30, "--resume", "--save", tmp_path / "p.npz")
    assert resumed["ran"] == list(range(11, 31))  # it started after the checkpoint, not from step 0
    after = metric_lines(tmp_path / "w")
    assert json.loads(after[0]).get("marker") == "written before the kill"
    assert [json.loads(x)["step"] for x in after] == list(range(1, 31))  # steps 11-12 of the killed run dropped
    # the same parameters as the uninterrupted run: the optimiser state came back with the checkpoint (a fresh
    # AdamW state at step 10 would give other parameters)
    for a, b in zip(params_of(full_dir / "p.npz"), params_of(tmp_path / "p.npz")):
        np.testing.assert_allclose(a, b, atol=1e-6)
    np.testing.assert_allclose(losses(tmp_path / "w"), losses(full_dir / "w"), atol=1e-6)


@pytest.mark.xdist_group("full_run")
def test_four_devices_give_the_same_losses(full_run, tmp_path):
    full_dir, one = full_run
    assert one["devices"] == 1
    flags = (os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4").strip()
    four = run_helper(tmp_path / "w", full_dir / "cache", 6, env={"XLA_FLAGS": flags})
    assert four["devices"] == 4  # the batch of 8 really was split over four devices
    np.testing.assert_allclose(losses(tmp_path / "w"), losses(full_dir / "w")[:6], atol=1e-5, rtol=0)


def test_resume_needs_a_checkpoint_and_refuses_to_overwrite(tmp_path):
    cfg = TrainConfig(steps=2, batch_size=2, checkpoint_every=1, log_every=1)
    kw = dict(init_params=lambda r: {"w": jnp.zeros(3)}, loss_fn=lambda p, b, r: (jnp.sum((p["w"] - b["x"]) ** 2), {}),
              get_batch=lambda idx: {"x": np.ones((len(idx), 3), np.float32)}, num_examples=4, config=cfg, run_config={})
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        fit(workdir=tmp_path / "w", resume=True, **kw)
    fit(workdir=tmp_path / "w", **kw)
    with pytest.raises(FileExistsError, match="already has checkpoints"):
        fit(workdir=tmp_path / "w", **kw)


def test_learning_rate_schedules_match_hand_values():
    # warm-up 0 → 1e-3 over 10 steps, then a half cosine to 1e-5 at step 110
    cos = learning_rate_schedule(TrainConfig(steps=110, learning_rate=1e-3, warmup_steps=10, lr_schedule="cosine",
                                             final_lr_fraction=0.01))
    hand = {0: 0.0, 5: 5e-4, 10: 1e-3, 60: 1e-5 + (1e-3 - 1e-5) * 0.5, 85: 1e-5 + (1e-3 - 1e-5) * 0.5 * (1 - 0.5 ** 0.5),
            110: 1e-5, 200: 1e-5}  # step 85: a quarter of the way from the end, cos(3π/4) = −√½
    for step, lr in hand.items():
        np.testing.assert_allclose(float(cos(step)), lr, rtol=1e-5, atol=1e-12, err_msg=f"step {step}")
    # decay_steps moves the end of the decay independently of the run's length
    late = learning_rate_schedule(TrainConfig(steps=50, learning_rate=1.0, lr_schedule="cosine", decay_steps=100))
    np.testing.assert_allclose(float(late(50)), 0.5, rtol=1e-6)
    warm = learning_rate_schedule(TrainConfig(steps=100, learning_rate=2e-3, warmup_steps=4))
    assert [round(float(warm(s)), 9) for s in (0, 2, 4, 99)] == [0.0, 1e-3, 2e-3, 2e-3]
    assert learning_rate_schedule(TrainConfig(learning_rate=3e-4)) == 3e-4
    with pytest.raises(ValueError, match="lr_schedule must be one of"):
        TrainConfig(lr_schedule="linear")
    with pytest.raises(ValueError, match="final_lr_fraction"):
        TrainConfig(final_lr_fraction=1.5)
    with pytest.raises(ValueError, match="not after the 20 warm-up steps"):
        TrainConfig(steps=20, warmup_steps=20, lr_schedule="cosine")


@pytest.mark.parametrize("field, value, says", [
    ("steps", 0, "steps must be a whole number of at least 1, got 0"),
    ("batch_size", -2, "batch_size must be a whole number of at least 1, got -2"),
    ("checkpoint_every", 0, "checkpoint_every must be a whole number of at least 1, got 0"),  # was a modulo by zero
    ("log_every", 2.5, "log_every must be a whole number of at least 1, got 2.5"),
    ("keep_checkpoints", 0, "keep_checkpoints must be"),
    ("warmup_steps", -1, "warmup_steps must be a whole number of at least 0, got -1"),
    ("decay_steps", 0, "decay_steps must be None or a whole number of at least 1, got 0"),
    ("learning_rate", 0.0, "learning_rate must be a positive number, got 0.0"),
    ("learning_rate", float("nan"), "learning_rate must be a positive number, got nan"),
    ("weight_decay", -1e-4, "weight_decay must be a number of at least 0"),
    ("clip_norm", 0.0, "clip_norm must be None or a positive number, got 0.0"),
])
def test_train_config_refuses_values_out_of_range(field, value, says):
    with pytest.raises(ValueError, match=f"TrainConfig.{says}"):
        TrainConfig(**{field: value})
    TrainConfig(steps=1, batch_size=1, checkpoint_every=1, log_every=1, warmup_steps=0, clip_norm=0.5, weight_decay=0.0)


def test_resume_keeps_the_learning_rate_schedule(tmp_path):
    kw = dict(init_params=lambda r: {"w": jnp.zeros(3)}, loss_fn=lambda p, b, r: (jnp.sum((p["w"] - b["x"]) ** 2), {}),
              get_batch=lambda idx: {"x": np.ones((len(idx), 3), np.float32)}, num_examples=4, run_config={})
    cfg = TrainConfig(steps=4, batch_size=2, checkpoint_every=2, log_every=1, lr_schedule="cosine", learning_rate=1e-2)
    fit(workdir=tmp_path, config=cfg, **kw)
    with pytest.raises(ValueError, match="decays its learning rate until step 4, this run until step 6; set decay_steps=4"):
        fit(workdir=tmp_path, config=TrainConfig(**{**cfg.__dict__, "steps": 6}), resume=True, **kw)
    with pytest.raises(ValueError, match="trained with seed 0, not 3"):
        fit(workdir=tmp_path, config=TrainConfig(**{**cfg.__dict__, "seed": 3}), resume=True, **kw)
    with pytest.raises(ValueError, match="'cosine' learning-rate schedule, not 'constant'"):
        fit(workdir=tmp_path, config=TrainConfig(**{**cfg.__dict__, "lr_schedule": "constant"}), resume=True, **kw)
    params, m = fit(workdir=tmp_path, config=TrainConfig(**{**cfg.__dict__, "steps": 6, "decay_steps": 4}),
                    resume=True, **kw)
    assert m["step"] == 6


def test_non_finite_loss_stops_and_keeps_last_good_checkpoint(tmp_path):
    cfg = TrainConfig(steps=10, batch_size=2, checkpoint_every=2, log_every=1, learning_rate=1e-2)

    def loss_fn(p, b, r):
        # finite for the first batches, then a NaN arrives in the data at step 5
        return jnp.sum((p["w"] - b["x"]) ** 2), {}

    def get_batch(idx):
        x = np.ones((len(idx), 3), np.float32)
        get_batch.calls += 1
        if get_batch.calls == 6:
            x[0, 0] = np.nan
        return {"x": x}

    get_batch.calls = 0
    with pytest.raises(NonFiniteLossError, match="step 5.*last good checkpoint is step 4"):
        fit(workdir=tmp_path, init_params=lambda r: {"w": jnp.zeros(3)}, loss_fn=loss_fn, get_batch=get_batch,
            num_examples=8, config=cfg, run_config={})
    steps = sorted(int(d.name) for d in (tmp_path / "checkpoints").iterdir() if d.name.isdigit())
    assert steps[-1] == 4


def test_batch_indices_are_deterministic_epochs():
    a = np.concatenate([batch_indices(s, 10, 4, seed=1) for s in range(5)])
    assert sorted(a[:10]) == list(range(10)) and sorted(a[10:20]) == list(range(10))
    np.testing.assert_array_equal(batch_indices(3, 10, 4, 1), batch_indices(3, 10, 4, 1))
    assert not np.array_equal(batch_indices(0, 10, 4, 1), batch_indices(0, 10, 4, 2))


@pytest.mark.xdist_group("full_run")
def test_fdelta_loads_from_its_training_workdir(full_run):
    from helpers import tree_allclose

    from jaxcontact import fdelta

    full_dir, _ = full_run
    model = fdelta.load(full_dir / "w")
    assert model.info["step"] == 30 and model.config.channels == 8
    saved = params_of(full_dir / "p.npz")
    import jax

    tree_allclose([np.asarray(x) for x in jax.tree_util.tree_leaves(model.params)], saved)
    # the parameters alone are restored, after the checkpoint's own tree is checked against the template:
    # a leaf more, a leaf fewer or another shape is refused by name (a partial restore alone would not)
    from jaxcontact.training import restore_params

    tmpl = jax.tree_util.tree_map(lambda a: jax.ShapeDtypeStruct(np.shape(a), np.asarray(a).dtype), model.params)
    got, step = restore_params(full_dir / "w", tmpl, step=25)
    assert step == 25 and all(isinstance(a, np.ndarray) for a in jax.tree_util.tree_leaves(got))
    assert not all(np.array_equal(a, b) for a, b in zip(jax.tree_util.tree_leaves(got), saved))  # step 25, not 30
    first = next(iter(tmpl))
    more = {**tmpl, "extra": jax.ShapeDtypeStruct((2,), np.float32)}
    fewer = {k: v for k, v in tmpl.items() if k != first}
    wider = jax.tree_util.tree_map(lambda t: jax.ShapeDtypeStruct(t.shape + (1,), t.dtype), tmpl)
    for bad, where in ((more, "params['extra']: this model's (2,), the checkpoint's None"),
                       (fewer, f"params['{first}']"), (wider, "this model's (")):
        with pytest.raises(ValueError, match="does not hold this model's parameters") as e:
            restore_params(full_dir / "w", bad)
        assert where in str(e.value)


def test_a_batch_the_devices_cannot_share_is_refused():
    code = ("import jax.numpy as jnp, numpy as np\n"
            "from jaxcontact.training import TrainConfig, fit\n"
            "try:\n"
            "    fit(workdir='unused', init_params=lambda r: {'w': jnp.zeros(3)}, loss_fn=lambda p, b, r: (jnp.sum(p['w']), {}),\n"
            "        get_batch=lambda i: {'x': np.zeros((len(i), 3))}, num_examples=8, run_config={},\n"
            "        config=TrainConfig(steps=1, batch_size=6))\n"
            "except ValueError as e:\n"
            "    print(e)\n")
    flags = (os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4").strip()
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=d,
                             env=dict(os.environ, XLA_FLAGS=flags), timeout=120)
        assert "batch size 6 is not divisible by the 4 devices" in out.stdout, out.stderr[-2000:]
        assert not (Path(d) / "unused").exists()  # refused before anything is written
