"""Style-transfer speed: the generator's training step (``cpu`` and ``paper`` configurations) and the warm
time of ``transfer_clip`` on a 10 s clip, and of locking that output's feet as ``jaxcontact transfer
--lock-feet`` does.

    python benchmarks/transfer.py [--repeats 5] [--configs cpu paper] [--dials TRAJECTORY CONTACT]

Training step: forward, backward and AdamW update of the paper's loss (G_ccc, G_sss, G_scc, G_ssc and both
cycles through the frozen bundled manifold and f_δ) on a batch of the configuration's size (random windows
of the manifold's length), jitted once with the frozen models as an argument, as the training loop passes
them; compile time is the first call's minus a warm call's, the step time the median of ``--repeats`` warm
calls. Transfer: the bundled walk's first 300 frames (10 s at 30 fps) as content and a 10 s styled walk as
style, with the generator ``--checkpoint`` (default: the bundled one) at the dials its file carries and,
with ``--dials``, at those too (e.g. ``code code``, the paper's), windows cross-faded; the median of
``--repeats`` warm calls. ``--configs`` with no name skips the training steps. Run it alone: the figures are wall-clock seconds on whatever else the machine is
doing.
"""

import argparse
import dataclasses
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import optax

import jaxcontact as jc
from jaxcontact.transfer import CONFIGS, TransferModel, transfer_loss
from jaxcontact.transfer.model import init_params, skeleton_graph

CLIP = Path(__file__).resolve().parents[1] / "jaxcontact" / "data" / "clips" / "dataset-2_walk_normal_001.bvh.gz"


def _median_time(fn, repeats):
    t = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - t
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    warm = float(np.median(times))
    return first - warm, warm


def bench_step(name, repeats):
    from jaxcontact.training import make_optimizer

    m, f = jc.load_manifold(), jc.load_fdelta()
    cfg = CONFIGS[name]
    L, W = m.latent_shape(m.window)
    gcfg = dataclasses.replace(cfg.model, latent_tokens=L, latent_width=W)
    graph = skeleton_graph(m.skeleton, m.profile)
    J, T, B = m.num_joints, m.window, cfg.train.batch_size
    params = init_params(gcfg, graph, J, T)
    frozen = TransferModel(gcfg, None, np.zeros((J, 12), np.float32), np.ones((J, 12), np.float32), m, f, graph)
    rng = np.random.default_rng(0)
    batch = {k: jnp.asarray(rng.normal(size=(B, T, J, 12) if k[0] == "x" else (B, T, 3)), jnp.float32)
             for k in ("x_c", "h_c", "x_s", "h_s")}
    tx = make_optimizer(cfg.train)
    lf = transfer_loss(cfg.weights)

    @jax.jit
    def step(p, s, key, frozen):  # the frozen models are an argument, as in the training loop, not constants
        (loss, _), g = jax.value_and_grad(lf, has_aux=True)(p, batch, key, frozen)
        up, s = tx.update(g, s, p)
        return optax.apply_updates(p, up), s, loss

    state = tx.init(params)
    compile_s, warm = _median_time(lambda: step(params, state, jax.random.PRNGKey(0), frozen), repeats)
    n = sum(int(np.prod(a.shape)) for a in jax.tree_util.tree_leaves(params))
    print(f"train step {name:5s}: batch {B} × {T} frames, {n / 1e6:.2f} M parameters | compile {compile_s:.1f} s | "
          f"step {warm:.3f} s (median of {repeats})")


def bench_transfer(checkpoint, style_path, repeats, dials=None):
    from jaxcontact.transfer import load
    from jaxcontact.transfer.api import transfer_clip

    model = load(checkpoint)
    content = jc.encode_motion(jc.load_bvh(CLIP), model.manifold.profile)
    style = jc.encode_motion(jc.load_bvh(style_path), model.manifold.profile)
    c = (content.features[:300], content.hip[:300])
    s = (style.features[:300], style.hip[:300])
    for m in [model] + ([model.with_dials(*dials)] if dials else []):
        compile_s, warm = _median_time(lambda: transfer_clip(m, c, s), repeats)  # noqa: B023
        print(f"transfer_clip, {len(c[1]) / 30:.1f} s content and style ({len(c[1])} frames), dials {m.rules.trajectory_dial} "
              f"(trajectory) and {m.rules.contact_dial} (contact): compile {compile_s:.1f} s | warm {warm:.3f} s (median of {repeats})")
    # the foot lock of `jaxcontact transfer --lock-feet` on that output: f_δ of its hip, then the IK
    from jaxcontact.manifold import decoded_motion
    from jaxcontact.transfer.api import lock_output_feet

    feats, hip = transfer_clip(model, c, s)
    m = model.manifold
    raw = jc.load_bvh(CLIP)
    clip = jc.encode_motion(raw.replace(rotations=raw.rotations[:300], translations=raw.translations[:300]), m.profile)
    motion = decoded_motion(m, clip, feats, hip)
    locked = lambda: lock_output_feet(model, clip, motion, hip).rotations  # noqa: E731

    compile_s, warm = _median_time(locked, repeats)
    print(f"foot lock of that output (f_δ of its hip, then lock_motion): compile {compile_s:.1f} s | warm {warm:.3f} s "
          f"(median of {repeats})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--configs", nargs="*", default=["cpu", "paper"], choices=sorted(CONFIGS))
    ap.add_argument("--dials", nargs=2, metavar=("TRAJECTORY", "CONTACT"),
                    help="also time transfer_clip at these dials (code|path, code|gait|timing)")
    ap.add_argument("--checkpoint", help="generator for the transfer timing (default: the bundled one)")
    ap.add_argument("--style", default=str(jc.datasets.mocap_dir() / "bandai-namco-2" / "data" / "dataset-2_walk_elderly_001.bvh.gz"),
                    help="the style clip (default: a dataset-2 elderly walk from the shared motion capture)")
    args = ap.parse_args()
    print(f"device: {jax.devices()[0].device_kind} ({jax.default_backend()})")
    for name in args.configs:
        bench_step(name, args.repeats)
    bench_transfer(args.checkpoint, args.style, args.repeats, args.dials)


if __name__ == "__main__":
    main()
