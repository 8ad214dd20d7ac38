"""Where a manifold's contacts go wrong: judged on the decoded features, after velocity-based and after
position-based reconstruction, for the posterior mean and for prior samples, on the first held-out
windows of the Bandai split (optionally training a short run first).

    python experiments/manifold_diagnose.py --workdir runs/W [--steps N --beta B] [--windows 96] [--split test]

Prints one JSON line: contact (precision, recall) per judging, the data's own through each path, the mean
normalised feature error of posterior and prior decodes, the mean gap between the foot heights after
velocity-based reconstruction and the decoded ones at a few frames (posterior), and latent statistics (KL per element, the std
of μ, the mean σ).
"""

import argparse
import dataclasses
import json
import time
from pathlib import Path

import jax
import numpy as np

from jaxcontact import datasets as D
from jaxcontact import manifold as mf
from jaxcontact.manifold import CONFIGS as PRESETS
from jaxcontact.manifold import load as load_manifold, train_manifold
from jaxcontact.metrics import contact_precision_recall
from jaxcontact.representation.contacts import feature_contacts, foot_contacts


def pr(pred, refs):
    c = contact_precision_recall(list(pred), list(refs))
    return round(c.precision, 3), round(c.recall, 3)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--steps", type=int, help="train (or resume) the cpu preset to this many steps first")
    ap.add_argument("--beta", type=float, help="β for that training run")
    ap.add_argument("--variant", default="sequence")
    ap.add_argument("--windows", type=int, default=96)
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--split", default="test", choices=("train", "test"))
    a = ap.parse_args()
    mocap = D.mocap_dir()
    cfg = PRESETS["cpu"]
    model_cfg = dataclasses.replace(cfg.model, variant=a.variant, **({"beta": a.beta} if a.beta else {}))
    cfg = dataclasses.replace(cfg, model=model_cfg)
    ds = D.build_dataset([mocap / "bandai-namco-1", mocap / "bandai-namco-2"], cfg.data)
    if a.steps:
        cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, steps=a.steps))
        t0 = time.time()
        train_manifold(ds, a.workdir, cfg, resume=(Path(a.workdir) / "checkpoints").is_dir(),
                       callback=lambda s, m: print(f"step {s} rec {m['reconstruction']:.4f} kl {m['kl']:.3f} "
                                                   f"{time.time() - t0:.0f} s", flush=True))
    model = load_manifold(a.workdir)
    ids = ds.window_ids(a.split)[: a.windows]
    feet = model.feet()
    b = ds.batch(ids)
    ref = b["contacts"].astype(bool)
    eps = (ds.config.eps_v, ds.config.eps_h)
    animate = jax.jit(mf.animate, static_argnames=("mode",))

    def judged(name, f, h, r):
        out = {f"{name}_features": pr(np.asarray(feature_contacts(f, feet, *eps)), r)}
        for m in ("velocity", "position"):
            out[f"{name}_{m}"] = pr(np.asarray(foot_contacts(animate(model, f, h, rules=model.rules.replace(mode=m)), feet, *eps)), r)
        return out

    feats, hip = b["features"], b["hip"]
    res = judged("data", feats, hip, ref)
    mu, lv = jax.jit(mf.encode)(model, feats, hip)
    post = np.asarray(mf.per_joint(model, jax.jit(mf.decode)(model, mu, hip)))
    n = a.samples
    prior = np.asarray(mf.per_joint(model, jax.jit(mf.sample, static_argnums=2)(model, hip, n, jax.random.PRNGKey(1))))
    res.update(judged("posterior", post, hip, ref))
    res.update(judged("prior", prior.reshape((-1,) + prior.shape[2:]), np.repeat(hip, n, 0), np.repeat(ref, n, 0)))
    # how far velocity-based reconstruction moves the feet off the decoded heights, by frame
    gp = np.asarray(animate(model, post, hip))[..., list(feet), 1]
    drift = np.abs(gp - post[..., list(feet), 1]).mean(axis=(0, 2))
    res["posterior_foot_height_drift_cm"] = {int(t): round(float(drift[t]), 2) for t in (0, 16, 32, len(drift) - 1)}
    std = model.feature_std
    res["posterior_feature_error"] = float(np.abs((post - feats) / std).mean())
    res["prior_feature_error"] = float(np.abs((prior - feats[:, None]) / std).mean())
    mu, lv = np.asarray(mu), np.asarray(lv)
    res["kl_per_element"] = float(np.mean(0.5 * (mu**2 + np.exp(lv) - 1 - lv)))
    res["mu_std"], res["sigma_mean"] = float(mu.std()), float(np.exp(0.5 * lv).mean())
    print(json.dumps({"workdir": Path(a.workdir).name, "split": a.split, "windows": len(ids), "samples": n,
                      "step": model.info.get("step"), **res}), flush=True)


if __name__ == "__main__":
    main()
