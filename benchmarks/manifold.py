"""Manifold training throughput for the `paper` and `cpu` configurations on this machine.

    python benchmarks/manifold.py [--steps 5] [--configs paper cpu]

For each configuration: compile time of the jitted training step, steady-state seconds per step,
training steps per second and joint-frames per second (batch × window × joints), the FLOP count of one
step from XLA's cost analysis and the implied FLOP/s. Synthetic inputs of the Bandai shape (21 joints,
64-frame windows); the batch size is the configuration's own.
"""

import argparse
import time

import jax
import jax.numpy as jnp

from jaxcontact.manifold import CONFIGS as PRESETS
from jaxcontact.manifold import manifold_loss
from jaxcontact.nn.manifold import Manifold
from jaxcontact.training import TrainState, make_optimizer, make_train_step

J, T = 21, 64


def bench(name, steps):
    cfg = PRESETS[name]
    B = cfg.train.batch_size
    net = Manifold(cfg.model, 12 * J)
    rng = jax.random.PRNGKey(0)
    x = jax.random.normal(rng, (B, T, 12 * J))
    h = jax.random.normal(rng, (B, T, 3))
    params = net.init({"params": rng}, x[:1], h[:1])["params"]
    n_params = sum(p.size for p in jax.tree_util.tree_leaves(params))
    tx = make_optimizer(cfg.train)
    state = TrainState(jnp.zeros((), jnp.int32), params, tx.init(params))
    stats = (jnp.zeros((J, 12)), jnp.ones((J, 12)), jnp.ones(3))  # unit statistics: only the cost matters
    step = jax.jit(make_train_step(manifold_loss(net, cfg.model, stats, (3, 4, 7, 8), 1.0), tx), donate_argnums=(0,))
    batch = {"x": x, "h": h}
    t0 = time.perf_counter()
    compiled = step.lower(state, batch, rng).compile()
    compile_s = time.perf_counter() - t0
    cost = compiled.cost_analysis()
    cost = cost[0] if isinstance(cost, (list, tuple)) else cost
    flops = float(cost.get("flops", float("nan")))
    state, m = compiled(state, batch, rng)
    jax.block_until_ready(m["loss"])
    t0 = time.perf_counter()
    for _ in range(steps):
        state, m = compiled(state, batch, rng)
    jax.block_until_ready(m["loss"])
    per = (time.perf_counter() - t0) / steps
    print(f"{name:>6}: {n_params / 1e6:6.2f} M params, batch {B} x {T} frames x {J} joints | compile {compile_s:6.1f} s | "
          f"{per:7.3f} s/step = {1 / per:6.2f} steps/s, {B * T * J / per / 1e3:8.1f} k joint-frames/s | "
          f"{flops / 1e9:8.1f} GFLOP/step -> {flops / per / 1e9:6.1f} GFLOP/s")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--configs", nargs="+", default=["paper", "cpu"])
    args = ap.parse_args()
    print(f"device: {jax.devices()[0].device_kind} ({jax.default_backend()}) x {jax.device_count()}")
    for name in args.configs:
        bench(name, args.steps)


if __name__ == "__main__":
    main()
