"""Where the manifold's training step spends its time in JAX, beside torch: forward and gradient times of
the same loss on the same batch, and the compiled JAX gradient's time by kind of XLA operation (from a
JAX profiler trace).

    python benchmarks/profile_step.py [--config cpu] [--repeats 8]

Run it alone: the figures are wall-clock milliseconds on this machine's CPU, float32.
"""

import argparse
import collections
import gzip
import json
import os
import re
import tempfile
from pathlib import Path

import jax
import torch
from vs_torch import manifold_case, timed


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
    _, params, loss, batch, key, tnet, tloss = manifold_case(args.config)
    fwd, grad = jax.jit(loss), jax.jit(jax.grad(loss))
    ms = lambda fn: 1000.0 * timed(fn, args.repeats)[1]  # noqa: E731
    j_fwd = ms(lambda: jax.block_until_ready(fwd(params, batch, key)))
    j_grad = ms(lambda: jax.block_until_ready(grad(params, batch, key)))

    def t_fwd():
        with torch.no_grad():
            tloss(tnet)

    def t_grad():
        tnet.zero_grad(set_to_none=True)
        tloss(tnet).backward()

    t_f, t_g = ms(t_fwd), ms(t_grad)
    print(f"manifold `{args.config}`, batch {batch['x'].shape[0]} x {batch['x'].shape[1]} frames, float32, torch on {torch.get_num_threads()} threads")
    print(f"  forward:            JAX {j_fwd:8.1f} ms   torch eager {t_f:8.1f} ms")
    print(f"  forward + backward: JAX {j_grad:8.1f} ms   torch eager {t_g:8.1f} ms")
    print(f"  backward alone:     JAX {j_grad - j_fwd:8.1f} ms   torch eager {t_g - t_f:8.1f} ms")
    total, count, n = op_kinds(lambda: jax.block_until_ready(grad(params, batch, key)), args.repeats)
    all_ms = sum(total.values())
    print(f"JAX gradient by XLA operation kind ({all_ms:.1f} ms of traced operations per call):")
    for kind, ms in total.most_common(10):
        print(f"  {ms:8.2f} ms  {100 * ms / all_ms:5.1f} %  {count[kind] // n:4d} ops  {kind}")


if __name__ == "__main__":
    main()
