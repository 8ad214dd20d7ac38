"""Where the manifold's training step spends its time in JAX, beside torch: forward and gradient times of
the same loss on the same batch, and the compiled JAX gradient's time by kind of XLA operation (from a
JAX profiler trace).

    python benchmarks/profile_step.py [--config cpu] [--repeats 8]

Run it alone: the figures are wall-clock milliseconds on this machine's CPU, float32.
"""

import argparse
import os
import collections
import gzip
import json
import re
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import torch

from jaxcontact import manifold as M
from jaxcontact.manifold import CONFIGS
from jaxcontact.manifold.losses import manifold_loss
from jaxcontact.manifold.model import init_params, latent_shape
from jaxcontact.nn.manifold import Manifold as JManifold
from jaxcontact.torch import flax_to_state_dict
from jaxcontact.torch.nets import Manifold as TManifold
from jaxcontact.torch.representation import manifold_loss as torch_manifold_loss

J, T = 21, 64


def median_ms(fn, repeats):
    fn()
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return 1000.0 * float(np.median(ts))


def op_kinds(fn, repeats):
    """Milliseconds per call by XLA operation kind (fusion names without their number), from a trace."""
    with tempfile.TemporaryDirectory() as d:
        with jax.profiler.trace(d, create_perfetto_trace=True):
            for _ in range(repeats):
                fn()
        trace = sorted(Path(d).glob("**/*.trace.json.gz"))[-1]
        events = json.load(gzip.open(trace))
    events = events["traceEvents"] if isinstance(events, dict) else events
    total, count = collections.Counter(), collections.Counter()
    for e in events:
        name = e.get("name", "")
        if e.get("ph") != "X" or "dur" not in e or name.startswith(("$", "ThunkExecutor", "SlinkyThreadPool", "Pjit")):
            continue
        kind = re.sub(r"\.\d+$", "", name)
        total[kind] += e["dur"] / 1000.0 / repeats
        count[kind] += 1
    return total, count, repeats


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", choices=("cpu", "paper"), default="cpu")
    ap.add_argument("--repeats", type=int, default=8)
    args = ap.parse_args()
    torch.set_num_threads(os.cpu_count())
    tc = CONFIGS[args.config]
    cfg, B = tc.model, tc.train.batch_size
    bundled = M.load()
    stats = (np.asarray(bundled.feature_mean), np.asarray(bundled.feature_std), np.asarray(bundled.hip_std))
    feet = bundled.feet()
    rng = np.random.default_rng(0)
    x = rng.normal(size=(B, T, 12 * J)).astype(np.float32)
    h = rng.normal(size=(B, T, 3)).astype(np.float32)
    net, params = JManifold(cfg, 12 * J), init_params(cfg, J)
    loss = manifold_loss(net, cfg, stats, feet, 0.5)
    batch, key = {"x": jnp.asarray(x), "h": jnp.asarray(h)}, jax.random.PRNGKey(0)
    fwd = jax.jit(lambda p: loss(p, batch, key)[0])
    grad = jax.jit(jax.grad(lambda p: loss(p, batch, key)[0]))
    j_fwd = median_ms(lambda: jax.block_until_ready(fwd(params)), args.repeats)
    j_grad = median_ms(lambda: jax.block_until_ready(grad(params)), args.repeats)

    tnet = TManifold(cfg, 12 * J)
    tnet.load_state_dict(flax_to_state_dict(params))
    tnet.train()
    xt, ht = torch.from_numpy(x), torch.from_numpy(h)
    ts = tuple(torch.from_numpy(np.array(s)) for s in stats)
    eps = torch.randn((B,) + latent_shape(cfg, T))

    def t_fwd():
        with torch.no_grad():
            torch_manifold_loss(tnet, cfg, xt, ht, eps, ts, feet, 0.5)

    def t_grad():
        tnet.zero_grad(set_to_none=True)
        torch_manifold_loss(tnet, cfg, xt, ht, eps, ts, feet, 0.5)[0].backward()

    t_f, t_g = median_ms(t_fwd, args.repeats), median_ms(t_grad, args.repeats)
    print(f"manifold `{args.config}`, batch {B} x {T} frames, float32, torch on {torch.get_num_threads()} threads")
    print(f"  forward:            JAX {j_fwd:8.1f} ms   torch eager {t_f:8.1f} ms")
    print(f"  forward + backward: JAX {j_grad:8.1f} ms   torch eager {t_g:8.1f} ms")
    print(f"  backward alone:     JAX {j_grad - j_fwd:8.1f} ms   torch eager {t_g - t_f:8.1f} ms")
    total, count, n = op_kinds(lambda: jax.block_until_ready(grad(params)), args.repeats)
    all_ms = sum(total.values())
    print(f"JAX gradient by XLA operation kind ({all_ms:.1f} ms of traced operations per call):")
    for kind, ms in total.most_common(10):
        print(f"  {ms:8.2f} ms  {100 * ms / all_ms:5.1f} %  {count[kind] // n:4d} ops  {kind}")


if __name__ == "__main__":
    main()
