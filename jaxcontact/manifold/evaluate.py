"""Evaluating the manifold: prior samples along held-out hip trajectories, reconstructed and scored
against the clips that gave the hips (contact precision-recall, FMD on velocities, foot skating,
reconstruction error, diversity)."""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..core.checks import check_count
from ..datasets import WindowDataset
from ..metrics import contact_precision_recall, fmd_velocity, foot_skating
from ..representation.contacts import feature_contacts, foot_contacts
from ..representation.features import integrate_hip, joint_velocities
from .model import ManifoldModel, animate, decode, encode, per_joint, sample

__all__ = ["evaluate_manifold"]


@partial(jax.jit, static_argnames=("samples", "rules", "feet", "eps_v", "eps_h"))
def _evaluate_batch(model, features, hip, rng, *, samples, rules, feet, eps_v, eps_h):
    """Real, encoded-decoded and sampled motions of a batch of windows, as joint positions, and the
    samples' contacts judged on their features."""
    B, T = hip.shape[:2]
    real_gp = animate(model, features, hip, rules=rules)
    mu, _ = encode(model, features, hip)
    rec_gp = animate(model, decode(model, mu, hip), hip, rules=rules)
    smp = sample(model, hip, samples, rng)  # (B, n, T, 12·J)
    hh = jnp.broadcast_to(hip[:, None], (B, samples, T, 3))
    smp_gp = animate(model, smp, hh, rules=rules)
    return real_gp, rec_gp, smp_gp, feature_contacts(per_joint(model, smp), feet, eps_v, eps_h)


@jax.jit
def _sample_velocities(gp, hip):
    """The velocity feature of reconstructed positions, with the heading integrated from the hip."""
    _, yaw = integrate_hip(hip)
    return joint_velocities(gp, yaw)


def evaluate_manifold(model: ManifoldModel, ds: WindowDataset, split="test", samples=20, *, rules=None,
                      seed=0, batch=16, max_windows=None) -> dict:
    """Sample ``samples`` motions per held-out hip trajectory (window) with z ~ N(0, I), reconstruct
    them and compare with the clip that gave the hip (see docs/models.md for the metric definitions).
    ``rules`` (an :class:`~jaxcontact.InferenceRules`: how it reconstructs) None: the model's
    own."""
    check_count("samples", samples)
    rules = model.rules if rules is None else rules
    ids = ds.window_ids(split)
    if max_windows is not None:
        ids = ids[:max_windows]
    if len(ids) == 0:
        raise ValueError(f"no windows in split {split!r}")
    feet = model.feet()
    cfg = ds.config
    settings = dict(samples=samples, rules=rules, feet=feet, eps_v=cfg.eps_v, eps_h=cfg.eps_h)

    rng = jax.random.PRNGKey(seed)
    pred_c, ref_c, proj_c, feat_c = [], [], [], []
    fv_s, fv_d, rec_err, div = [], [], [], []
    vel_s, vel_d = [], []
    for k in range(0, len(ids), batch):
        chunk = ids[k : k + batch]
        b = ds.batch(chunk)
        n_valid = len(chunk)
        if n_valid < batch:  # pad to a fixed batch so run() compiles once
            b = {key: np.concatenate([v, np.repeat(v[-1:], batch - n_valid, 0)]) for key, v in b.items()}
        real_gp, rec_gp, smp_gp, fc = (np.asarray(a)[:n_valid]
                                       for a in _evaluate_batch(model, b["features"], b["hip"], jax.random.fold_in(rng, k), **settings))
        ref = b["contacts"][:n_valid].astype(bool)
        sc = np.asarray(foot_contacts(smp_gp, feet, cfg.eps_v, cfg.eps_h))
        pc = np.asarray(foot_contacts(rec_gp, feet, cfg.eps_v, cfg.eps_h))
        for i in range(n_valid):
            for s in range(samples):
                pred_c.append(sc[i, s])
                feat_c.append(fc[i, s])
                ref_c.append(ref[i])
            proj_c.append(pc[i])
            fv_d.append(foot_skating(real_gp[i][:, list(feet)]))
            fv_s.extend(foot_skating(smp_gp[i, s][:, list(feet)]) for s in range(samples))
            rec_err.append(np.linalg.norm(rec_gp[i] - real_gp[i], axis=-1).mean())
            # diversity: mean pairwise distance between samples of one hip (all joints and frames)
            g = smp_gp[i].reshape(samples, -1, 3)
            dsum = [np.linalg.norm(g[a] - g[c], axis=-1).mean() for a in range(samples) for c in range(a + 1, samples)]
            div.append(np.mean(dsum) if dsum else 0.0)
        hip = b["hip"][:n_valid]
        vel_d.append(np.asarray(b["features"][:n_valid, ..., 3:6]).reshape(-1, model.num_joints, 3))
        vs = np.asarray(_sample_velocities(jnp.asarray(smp_gp), jnp.broadcast_to(hip[:, None], smp_gp.shape[:3] + (3,))))
        vel_s.append(vs.reshape(-1, model.num_joints, 3))
    counts = contact_precision_recall(pred_c, ref_c)
    proj = contact_precision_recall(proj_c, ref_c[::samples])
    feat = contact_precision_recall(feat_c, ref_c)
    vd, vsm = np.concatenate(vel_d), np.concatenate(vel_s)
    return {
        "contact_precision": counts.precision, "contact_recall": counts.recall,
        "fmd_vel": fmd_velocity(vsm, vd), "foot_skating": float(np.mean(fv_s)), "foot_skating_data": float(np.mean(fv_d)),
        "reconstruction_cm": float(np.mean(rec_err)),
        "projection_contact_precision": proj.precision, "projection_contact_recall": proj.recall,
        "sample_diversity_cm": float(np.mean(div)),
        "feature_contact_precision": feat.precision, "feature_contact_recall": feat.recall,
        "windows": int(len(ids)), "samples": samples, **rules.reconstruction(), "split": split,
        "events": counts.reference // samples if samples else 0,
    }
