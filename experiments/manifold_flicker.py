"""How often decoded stance feet flicker across the contact rule: contact events per leg and window and
the share of short contact/swing runs, for the data, the decoded features and the velocity-based
animation of prior samples.

    python experiments/manifold_flicker.py --workdir runs/manifold/sequence-cpu-no-extra-terms [--windows 64] [--samples 8]

Writes experiments/results/manifold/<workdir name>/flicker.json (held-out test windows).
"""

import argparse
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from common import RESULTS, bandai_folders, write_json

from jaxcontact import datasets as D
from jaxcontact.manifold import load as load_manifold, per_joint
from jaxcontact.representation.contacts import feature_contacts, foot_contacts


def interior_runs(c):
    """Lengths of the contact/swing runs of ``(..., T, 2)`` booleans that start and end inside the window."""
    out = []
    for w in np.asarray(c).reshape(-1, c.shape[-2], 2):
        for leg in range(2):
            change = np.nonzero(np.diff(w[:, leg].astype(int)))[0]
            out += list(np.diff(change))
    return np.asarray(out)


def summary(c):
    c = np.asarray(c)
    events = np.abs(np.diff(c.astype(int), axis=-2)).sum() / (np.prod(c.shape[:-2]) * 2)
    runs = interior_runs(c)
    return {"events_per_leg_window": float(events), "short_runs_le2": float((runs <= 2).mean()) if len(runs) else 0.0,
            "stance_fraction": float(c.mean())}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--windows", type=int, default=64)
    ap.add_argument("--samples", type=int, default=8)
    args = ap.parse_args()
    workdir = Path(args.workdir)
    m = load_manifold(workdir)
    config = json.loads((workdir / "config.json").read_text())
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig(**config["data_config"]))
    b = ds.batch(ds.window_ids("test")[: args.windows])
    feet = m.feet()
    smp = per_joint(m, m.sample(b["hip"], args.samples, jax.random.PRNGKey(0)))
    hh = jnp.broadcast_to(jnp.asarray(b["hip"])[:, None], smp.shape[:3] + (3,))
    out = {"workdir": workdir.name, "step": m.info.get("step"), "windows": args.windows, "samples": args.samples,
           "data": summary(b["contacts"].astype(bool)),
           "features": summary(feature_contacts(smp, feet, ds.config.eps_v, ds.config.eps_h)),
           "velocity_animation": summary(foot_contacts(m.animate(smp, hh), feet, ds.config.eps_v, ds.config.eps_h))}
    write_json(RESULTS / "manifold" / workdir.name / "flicker.json", out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
