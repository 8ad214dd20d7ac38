"""The evaluation behind the README's manifold numbers, on oracle samplers with known answers: samples that
are the data itself, and samples that stand still in the first frame's pose."""

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact import manifold
from jaxcontact.manifold import evaluate as E
from jaxcontact.representation.contacts import feature_contacts


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    src = D.discover([CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"])
    ds = D.build_dataset(sources=src, cache=tmp_path_factory.mktemp("c"))
    return jc.load_manifold(), ds


def oracle(kind):
    def run(model, features, hip, rng, *, samples, rules, feet, eps_v, eps_h):
        real = manifold.animate(model, features, hip, rules=rules)  # (B, T, J, 3)
        smp = real if kind == "data" else jnp.broadcast_to(real[:, :1], real.shape)
        smp = jnp.broadcast_to(smp[:, None], (smp.shape[0], samples) + smp.shape[1:])
        fc = feature_contacts(jnp.asarray(features), feet, eps_v, eps_h)
        # the encode → decode motion: the data itself, or the data moved 3 cm sideways and 4 cm forward
        rec = real if kind == "data" else real + jnp.array([3.0, 0.0, 4.0])
        return real, rec, smp, jnp.broadcast_to(fc[:, None], (fc.shape[0], samples) + fc.shape[1:])
    return run


def test_samples_that_are_the_data_score_as_the_data(setup, monkeypatch):
    model, ds = setup
    monkeypatch.setattr(E, "_evaluate_batch", oracle("data"))
    r = manifold.evaluate_manifold(model, ds, split="all", samples=3, batch=4, rules=jc.InferenceRules.paper())
    assert r["windows"] == len(ds.windows) == 12 and r["samples"] == 3
    assert r["reconstruction_cm"] == 0.0 and r["sample_diversity_cm"] == 0.0
    assert r["foot_skating"] == pytest.approx(r["foot_skating_data"], rel=1e-12)
    # velocities recomputed from the reconstructed positions (float32, heading integrated from the hip) against
    # the data's: equal to ~1e-4 cm per frame; the Fréchet distance's matrix square root leaves ~4e-3 on these
    # 252-dimensional, partly degenerate covariances (the bundled model scores 2.17)
    assert abs(r["fmd_vel"]) < 0.01
    # contacts of the reconstructed data against the data's own labels, and the labels read off the features
    assert r["contact_precision"] > 0.97 and r["contact_recall"] > 0.97
    assert r["projection_contact_precision"] == r["contact_precision"]
    assert r["feature_contact_precision"] > 0.97 and r["feature_contact_recall"] > 0.97
    assert (r["mode"], r["drift_gain"], r["split"]) == ("velocity", 0.0, "all")


def test_samples_that_stand_still_have_known_scores(setup, monkeypatch):
    model, ds = setup
    monkeypatch.setattr(E, "_evaluate_batch", oracle("still"))
    r = manifold.evaluate_manifold(model, ds, split="all", samples=2, batch=4, rules=jc.InferenceRules.paper())
    # no contact changes: nothing predicted (precision 0), nothing found (recall 0), no skating, no diversity
    assert r["contact_precision"] == 0.0 and r["contact_recall"] == 0.0 and r["events"] > 20
    assert r["foot_skating"] == 0.0 and r["sample_diversity_cm"] == 0.0
    assert r["reconstruction_cm"] == pytest.approx(5.0, abs=1e-5)  # |(3, 0, 4)| at every joint and frame
    # FMD of all-zero velocities against the data: ‖μ‖² + tr Σ of the data's normalised velocities
    b = ds.batch(ds.window_ids("all"))
    vd = b["features"][..., 3:6].reshape(-1, model.num_joints * 3).astype(np.float64)
    z = vd / (vd.std(0) + 1e-8)
    want = float(np.sum(z.mean(0) ** 2) + np.trace(np.cov(z, rowvar=False)))
    assert r["fmd_vel"] == pytest.approx(want, rel=1e-6)
    for bad in (0, -1, 2.0):
        with pytest.raises(ValueError, match=f"samples must be a whole number of at least 1, got {bad}"):
            manifold.evaluate_manifold(model, ds, split="all", samples=bad)
