"""JAX against PyTorch on the same networks, shapes, threads and dtype (float32), in one run.

    python benchmarks/vs_torch.py [--repeats 10] [--rows fdelta-train cpu-train paper-train decode fdelta-clip
                                  generator-train generator-forward transfer transfer-own-dials]
                                  [--remedy donate fused-attention]

Rows:
* ``fdelta-train``: f_δ training step (forward, backward, AdamW) on a batch of 256 × 64 frames;
* ``cpu-train`` / ``paper-train``: the manifold's training step (its β-VAE loss with the configuration's
  own terms; the ``cpu`` batch 32, the ``paper`` batch 128, windows of 64 frames);
* ``decode``: the bundled manifold decoding a batch of 32 windows;
* ``fdelta-clip``: f_δ over a 10 s clip (300 frames);
* ``generator-train``: the bundled (``cpu``) style-transfer generator's network, a training step (forward,
  backward, AdamW) on 16 pairs of 64-frame windows through a stand-in loss Σ H² + Σ z² (the paper's losses
  decode through the frozen manifold and f_δ; this row times the generator alone);
* ``generator-forward``: the same network's forward on those 16 pairs;
* ``transfer``: the bundled generator's window-level transfer with the paper's code dials on 16 pairs (hip
  hiding, codes, generator, the manifold's decoder), JAX ``vmap`` of ``transfer`` against
  ``jaxcontact.torch.transfer_module``;
* ``transfer-own-dials``: the same with the bundled file's own dials, its path and timing rules (weights 1, 0.5,
  0.5: the slow part of the hip moved half-way, the gaits re-timed through f_δ and blended half-way).

JAX: one ``jax.jit`` program per row. Torch: eager, and ``torch.compile`` (default mode) of the loss function
(training rows) or of the forward (inference rows). Each time is the median of ``--repeats`` warm calls after one warm-up call; the compile
time is the first call's minus the median. Torch runs on as many threads as XLA's CPU backend uses
(``torch.set_num_threads(os.cpu_count())``). Run it alone: the figures are wall-clock seconds.

Remedies tried on the JAX side (``--remedy``, each changes only how the JAX rows run): ``donate``, the
training steps donate the parameters and optimiser state (XLA updates them in place); ``fused-attention``,
every attention layer calls ``jax.nn.dot_product_attention`` (XLA's fused attention) instead of Flax's
einsum-softmax-einsum (layers with active dropout keep Flax's). XLA CPU flags go through ``XLA_FLAGS``.
"""

import argparse
import os
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax
import torch

from jaxcontact import fdelta as FD
from jaxcontact import manifold as M
from jaxcontact.fdelta import CONFIGS as FCONFIGS
from jaxcontact.manifold import CONFIGS as MCONFIGS
from jaxcontact.manifold.losses import manifold_loss
from jaxcontact.manifold.model import init_params as manifold_init
from jaxcontact.nn.contact_net import ContactNet as JContactNet
from jaxcontact.nn.contact_net import surrogate_bce
from jaxcontact.nn.manifold import Manifold as JManifold
from jaxcontact.torch import flax_to_state_dict, to_torch
from jaxcontact.torch.nets import ContactNet, Manifold
from jaxcontact.torch.representation import manifold_loss as torch_manifold_loss

J = 21


DONATE = {}


def jit_step(fn):
    """The JAX training step, compiled once; with the ``donate`` remedy its parameters and state are donated."""
    return jax.jit(fn, donate_argnums=(0, 1) if DONATE.get("on") else ())


def use_fused_attention():
    """Every ``flax.linen.MultiHeadDotProductAttention`` built from now on attends through
    ``jax.nn.dot_product_attention`` (same parameters and layout: batch, length, heads, features)."""
    import functools

    import flax.linen as nn

    base = nn.MultiHeadDotProductAttention
    flax_attention = nn.dot_product_attention

    def fused(query, key, value, bias=None, mask=None, *, dropout_rate=0.0, deterministic=True, **kw):
        if dropout_rate > 0.0 and not deterministic:
            return flax_attention(query, key, value, bias=bias, mask=mask, dropout_rate=dropout_rate,
                                  deterministic=deterministic, **kw)
        return jax.nn.dot_product_attention(query, key, value, bias=bias, mask=mask)

    nn.MultiHeadDotProductAttention = functools.partial(base, attention_fn=fused)


def timed(fn, repeats):
    t = time.perf_counter()
    fn()
    first = time.perf_counter() - t
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    med = float(np.median(ts))
    return max(first - med, 0.0), med


def jax_block(x):
    jax.block_until_ready(x)
    return x


def row_fdelta_train(repeats):
    cfg = FCONFIGS["paper"]
    net = JContactNet(cfg.model)
    from jaxcontact.fdelta.model import init_params

    params = init_params(cfg.model)
    rng = np.random.default_rng(0)
    h = rng.normal(size=(256, 64, 3)).astype(np.float32)
    y = (rng.random((256, 64, 2)) > 0.5).astype(np.float32)
    tx = optax.adamw(1e-4, weight_decay=1e-2)

    def step(p, s, h, y):
        g = jax.grad(lambda p: jnp.mean(surrogate_bce(net.apply({"params": p}, h), y)))(p)
        u, s = tx.update(g, s, p)
        return optax.apply_updates(p, u), s

    step = jit_step(step)
    state = [params, tx.init(params)]
    hj, yj = jnp.asarray(h), jnp.asarray(y)

    def jrun():
        state[0], state[1] = jax_block(step(state[0], state[1], hj, yj))

    tnet = ContactNet(cfg.model)
    tnet.load_state_dict(flax_to_state_dict(params))
    opt = torch.optim.AdamW(tnet.parameters(), lr=1e-4, weight_decay=1e-2)
    ht, yt = torch.from_numpy(h), torch.from_numpy(y)

    def tloss(net):
        z = net(ht) * (2.0 / 3.0)
        return torch.mean(torch.clamp(z, min=0) - z * yt + torch.log1p(torch.exp(-z.abs())))

    return jrun, _torch_steps(tnet, opt, tloss)


def _torch_steps(tnet, opt, tloss):
    def eager():
        opt.zero_grad(set_to_none=True)
        tloss(tnet).backward()
        opt.step()

    compiled_loss = torch.compile(tloss)  # the whole loss (a manifold's encode and decode are not its forward)

    def compiled():
        opt.zero_grad(set_to_none=True)
        compiled_loss(tnet).backward()
        opt.step()

    return eager, compiled


def manifold_case(name):
    """The manifold configuration ``name``'s training loss in JAX and in torch, on the same synthetic batch
    (its configuration's batch size × 64 frames, Bandai's 21 joints) and the same fresh weights:
    ``(cfg, params, jax_loss(params, batch, key) -> scalar, batch, key, torch net (train mode),
    torch_loss(net) -> scalar)``."""
    tc = MCONFIGS[name]
    cfg = tc.model
    B, T = tc.train.batch_size, 64
    net = JManifold(cfg, 12 * J)
    params = manifold_init(cfg, J)
    bundled = M.load()
    stats = (np.asarray(bundled.feature_mean), np.asarray(bundled.feature_std), np.asarray(bundled.hip_std))
    feet = bundled.feet()
    rng = np.random.default_rng(0)
    x = rng.normal(size=(B, T, 12 * J)).astype(np.float32)
    h = rng.normal(size=(B, T, 3)).astype(np.float32)
    lf = manifold_loss(net, cfg, stats, feet, 0.5)
    batch = {"x": jnp.asarray(x), "h": jnp.asarray(h)}
    key = jax.random.PRNGKey(0)

    tnet = Manifold(cfg, 12 * J)
    tnet.load_state_dict(flax_to_state_dict(params))
    tnet.train()
    xt, ht = torch.from_numpy(x), torch.from_numpy(h)
    ts = tuple(torch.from_numpy(np.array(s)) for s in stats)
    eps = torch.randn((B,) + M.model.latent_shape(cfg, T))

    def tloss(net_):
        return torch_manifold_loss(net_, cfg, xt, ht, eps, ts, feet, 0.5)[0]

    return cfg, params, (lambda p, b, k: lf(p, b, k)[0]), batch, key, tnet, tloss


def row_manifold_train(name, repeats):
    _, params, jloss, batch, key, tnet, tloss = manifold_case(name)
    tx = optax.adamw(1e-4, weight_decay=1e-2)

    def step(p, s, batch, key):
        g = jax.grad(jloss)(p, batch, key)
        u, s = tx.update(g, s, p)
        return optax.apply_updates(p, u), s

    step = jit_step(step)
    state = [params, tx.init(params)]

    def jrun():
        state[0], state[1] = jax_block(step(state[0], state[1], batch, key))

    opt = torch.optim.AdamW(tnet.parameters(), lr=1e-4, weight_decay=1e-2)
    return jrun, _torch_steps(tnet, opt, tloss)


def _no_grad_calls(eager_fn, compiled_fn, *args, **kwargs):
    """The torch side of an inference row: ``(eager, compiled)`` calls of the two functions on ``args`` and
    ``kwargs`` without autograd."""
    def call(fn):
        def run():
            with torch.no_grad():
                fn(*args, **kwargs)
        return run

    return call(eager_fn), call(compiled_fn)


def row_decode(repeats):
    m = M.load()
    rng = np.random.default_rng(0)
    z = rng.normal(size=(32,) + m.latent_shape(64)).astype(np.float32)
    h = rng.normal(size=(32, 64, 3)).astype(np.float32)
    dec = jax.jit(M.decode)
    zj, hj = jnp.asarray(z), jnp.asarray(h)
    tnet, _ = to_torch(m)
    zt, ht = torch.from_numpy(z), torch.from_numpy(h / np.asarray(m.hip_std))
    return (lambda: jax_block(dec(m, zj, hj))), _no_grad_calls(tnet.decode, torch.compile(tnet.decode), zt, ht)


def row_fdelta_clip(repeats):
    f = FD.load()
    h = np.random.default_rng(0).normal(size=(1, 300, 3)).astype(np.float32)
    prob = jax.jit(FD.hard_probability)
    hj = jnp.asarray(h)
    tnet, _ = to_torch(f)
    ht = torch.from_numpy(h / np.asarray(f.hip_std))
    comp = torch.compile(tnet)
    return (lambda: jax_block(prob(f, hj))), _no_grad_calls(lambda x: torch.clamp(tnet(x) / 6 + 0.5, 0, 1),
                                                            lambda x: torch.clamp(comp(x) / 6 + 0.5, 0, 1), ht)


def _generator_inputs(model, B, T=64):
    rng = np.random.default_rng(0)
    J = model.manifold.num_joints
    xs, xc = (rng.normal(size=(B, T, J, 12)).astype(np.float32) for _ in range(2))
    return xs, xc, rng.normal(size=(B, T, 3)).astype(np.float32)


def row_generator_train(repeats):
    """The bundled (``cpu``) generator's network, batch 16 × 64 frames, through a stand-in loss Σ H² + Σ z²
    (the paper's losses decode through the frozen manifold and f_δ, which this row leaves out)."""
    from jaxcontact import load_transfer
    from jaxcontact.torch.generator import Generator

    model = load_transfer()
    net = model.net
    xs, xc, h = _generator_inputs(model, 16)
    tx = optax.adamw(1e-4, weight_decay=1e-4)

    def loss(p, a, b, c):
        H, z = net.apply({"params": p}, a, b, c)
        return jnp.sum(H ** 2) + jnp.sum(z ** 2)

    def step(p, s, a, b, c):
        g = jax.grad(loss)(p, a, b, c)
        u, s = tx.update(g, s, p)
        return optax.apply_updates(p, u), s

    step = jit_step(step)
    state = [jax.tree_util.tree_map(jnp.asarray, model.params), None]
    state[1] = tx.init(state[0])
    args = tuple(jnp.asarray(a) for a in (xs, xc, h))

    def jrun():
        state[0], state[1] = jax_block(step(state[0], state[1], *args))

    tnet = Generator(model.config, model.graph)
    tnet.load_state_dict(flax_to_state_dict(model.params))
    tnet.train()
    opt = torch.optim.AdamW(tnet.parameters(), lr=1e-4, weight_decay=1e-4)
    targs = tuple(torch.from_numpy(a) for a in (xs, xc, h))

    def tloss(net_):
        H, z = net_(*targs)
        return H.pow(2).sum() + z.pow(2).sum()

    return jrun, _torch_steps(tnet, opt, tloss)


def row_generator_forward(repeats):
    """The bundled generator's network on 16 pairs of 64-frame windows: every code, then (H, z)."""
    from jaxcontact import load_transfer
    from jaxcontact.torch import to_torch

    model = load_transfer()
    net = model.net
    xs, xc, h = _generator_inputs(model, 16)
    fwd = jax.jit(lambda p, a, b, c: net.apply({"params": p}, a, b, c))
    args = tuple(jnp.asarray(a) for a in (xs, xc, h))
    tnet, _ = to_torch(model)
    targs = tuple(torch.from_numpy(a) for a in (xs, xc, h))
    return (lambda: jax_block(fwd(model.params, *args))), _no_grad_calls(tnet, torch.compile(tnet), *targs)


def row_transfer(repeats, own_dials: bool = False):
    """The bundled generator's window-level transfer on 16 pairs of 64-frame windows, JAX ``vmap`` of
    ``transfer`` against ``jaxcontact.torch.transfer_module``: with the paper's code dials (weights 1, 0, 0),
    or with ``own_dials`` the file's own path and timing dials (weights 1, 0.5, 0.5, the gaits re-timed)."""
    from jaxcontact import load_transfer
    from jaxcontact.torch import transfer_module
    from jaxcontact.transfer import transfer

    model = load_transfer()
    model = model if own_dials else model.with_dials("code", "code")
    weights = dict(style_weight=1.0, contact_weight=0.5, trajectory_weight=0.5) if own_dials else {}
    xs, xc, h = _generator_inputs(model, 16)
    motions = [(xs, h), (xc, h[::-1].copy())]
    run = jax.jit(jax.vmap(lambda c, s: transfer(model, c, s, **weights), in_axes=(0, 0)))
    jm = [tuple(jnp.asarray(a) for a in m) for m in motions]
    tmod = transfer_module(model)
    tm = [tuple(torch.from_numpy(a) for a in m) for m in motions]
    return (lambda: jax_block(run(*jm))), _no_grad_calls(tmod, torch.compile(tmod), *tm, **weights)


ROWS = {"fdelta-train": row_fdelta_train, "cpu-train": lambda r: row_manifold_train("cpu", r),
        "paper-train": lambda r: row_manifold_train("paper", r), "decode": row_decode, "fdelta-clip": row_fdelta_clip,
        "generator-train": row_generator_train, "generator-forward": row_generator_forward, "transfer": row_transfer,
        "transfer-own-dials": lambda r: row_transfer(r, own_dials=True)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS))
    ap.add_argument("--remedy", nargs="*", default=[], choices=("donate", "fused-attention"),
                    help="JAX-side remedies to apply (module docstring)")
    args = ap.parse_args()
    DONATE["on"] = "donate" in args.remedy
    if "fused-attention" in args.remedy:
        use_fused_attention()
    torch.set_num_threads(os.cpu_count())
    print(f"device: {jax.devices()[0].device_kind} ({jax.default_backend()}), torch {torch.__version__} on "
          f"{torch.get_num_threads()} threads, float32, median of {args.repeats} warm calls; JAX remedies: "
          f"{', '.join(args.remedy) or 'none'}; XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}")
    print(f"{'row':14s} {'jax s':>9s} {'eager s':>9s} {'compile s':>10s} | {'jax compile':>11s} {'torch.compile':>13s} | "
          f"JAX vs best torch")
    for name in args.rows:
        jrun, (eager, compiled) = ROWS[name](args.repeats)
        jc, jt = timed(jrun, args.repeats)
        _, et = timed(eager, args.repeats)
        tc, ct = timed(compiled, args.repeats)
        best = min(et, ct)
        print(f"{name:14s} {jt:9.4f} {et:9.4f} {ct:10.4f} | {jc:10.1f}s {tc:12.1f}s | {best / jt:.2f}× "
              f"({'JAX faster' if jt < best else 'torch faster'})", flush=True)


if __name__ == "__main__":
    main()
