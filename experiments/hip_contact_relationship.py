"""Supplement §3.1: hip velocity determines contact timing.

    python experiments/hip_contact_relationship.py [--seed 0]

Cuts the shared Bandai-Namco `walk` clips (every style) into 20-frame clips, min-max normalises each
clip's hip velocity (v_x, v_z, ω_y, per channel within the clip, removing the speed magnitude), clusters
them into 6 groups with k-means on the L2 distance, and measures how alike the contact patterns are
inside a cluster: the mean agreement (share of equal per-frame, per-leg contact states) over pairs of
clips in the same cluster, against random groups of the same sizes (200 permutations). Writes
experiments/results/representation/hip-contact-relationship/result.json and figure.png.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from jaxcontact.datasets import build_dataset, discover, mocap_dir

ROOT = Path(__file__).resolve().parents[1]
CLIP, K = 20, 6


def kmeans(x, k, rng, iters=100, restarts=10):
    """Plain k-means with k-means++ seeding; the best of ``restarts`` by inertia."""
    best = None
    for _ in range(restarts):
        centers = [x[rng.integers(len(x))]]
        for _ in range(1, k):
            d = np.min(((x[:, None] - np.array(centers)[None]) ** 2).sum(-1), axis=1)
            centers.append(x[rng.choice(len(x), p=d / d.sum())])
        c = np.array(centers)
        for _ in range(iters):
            lab = np.argmin(((x[:, None] - c[None]) ** 2).sum(-1), axis=1)
            new = np.array([x[lab == j].mean(0) if np.any(lab == j) else c[j] for j in range(k)])
            if np.allclose(new, c):
                break
            c = new
        inertia = ((x - c[lab]) ** 2).sum()
        if best is None or inertia < best[0]:
            best = (inertia, lab, c)
    return best[1], best[2]


def within_agreement(patterns, labels):
    """Mean over clusters (weighted by pairs) of the pairwise agreement of the contact patterns."""
    total, pairs = 0.0, 0
    flat = patterns.reshape(len(patterns), -1).astype(np.float64)
    for j in np.unique(labels):
        p = flat[labels == j]
        n = len(p)
        if n < 2:
            continue
        ones = p.sum(0)
        agree = (ones * (ones - 1) / 2 + (n - ones) * (n - ones - 1) / 2).sum() / p.shape[1]
        total += agree
        pairs += n * (n - 1) / 2
    return total / pairs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    mocap = mocap_dir()
    if not mocap.is_dir():
        sys.exit(f"shared motion capture not found at {mocap} (set JAXCONTACT_MOCAP)")
    sources = [s for s in discover([mocap / "bandai-namco-1", mocap / "bandai-namco-2"]) if s.content == "walk"]
    ds = build_dataset(sources=sources)
    hips, pats = [], []
    for c in range(ds.num_clips):
        sl = ds.clip_slice(c)
        h, con = np.asarray(ds.hip[sl]), np.asarray(ds.contacts[sl])
        for s in range(0, len(h) - CLIP + 1, CLIP):
            hips.append(h[s : s + CLIP])
            pats.append(con[s : s + CLIP])
    hips, pats = np.stack(hips), np.stack(pats)
    lo, hi = hips.min(1, keepdims=True), hips.max(1, keepdims=True)
    norm = (hips - lo) / np.maximum(hi - lo, 1e-8)
    rng = np.random.default_rng(args.seed)
    labels, centers = kmeans(norm.reshape(len(norm), -1), K, rng)
    within = within_agreement(pats, labels)
    base = np.array([within_agreement(pats, rng.permutation(labels)) for _ in range(200)])
    sizes = np.bincount(labels, minlength=K)
    # disagreement (1 - agreement) shrinks by this factor inside clusters
    result = {
        "clips": int(len(hips)), "clip_frames": CLIP, "clusters": K, "cluster_sizes": sizes.tolist(),
        "source_takes": len(sources),
        "within_cluster_agreement": float(within),
        "random_groups_agreement_mean": float(base.mean()), "random_groups_agreement_std": float(base.std()),
        "disagreement_ratio_random_over_within": float((1 - base.mean()) / (1 - within)),
        "z_score": float((within - base.mean()) / base.std()),
    }
    out = ROOT / "experiments" / "results" / "representation" / "hip-contact-relationship"
    out.mkdir(parents=True, exist_ok=True)
    (out / "result.json").write_text(json.dumps(result, indent=2))
    figure(out / "figure.png", norm, pats, labels, rng)
    print(json.dumps(result, indent=2))


def figure(path, norm, pats, labels, rng):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(K, 7, figsize=(14, 1.5 * K), gridspec_kw={"width_ratios": [2] + [1] * 6})
    for j in range(K):
        members = np.nonzero(labels == j)[0]
        ax = axes[j, 0]
        m = norm[members].mean(0)
        for ch, name in enumerate(("v_x", "v_z", "ω_y")):
            ax.plot(m[:, ch], label=name)
        ax.set_ylim(-0.05, 1.05)
        ax.set_yticks([])
        ax.set_ylabel(f"cluster {j}\n(n={len(members)})", fontsize=8)
        if j == 0:
            ax.legend(fontsize=6, ncol=3, loc="upper center")
            ax.set_title("mean normalised hip velocity", fontsize=9)
        pick = rng.choice(members, size=min(6, len(members)), replace=False)
        for k in range(6):
            a = axes[j, k + 1]
            a.set_xticks([])
            a.set_yticks([])
            if k < len(pick):
                a.imshow(pats[pick[k]].T, aspect="auto", cmap="Greens", vmin=0, vmax=1.3, interpolation="nearest")
            if j == 0 and k == 0:
                a.set_title("contacts of 6 clips (top: left, bottom: right)", fontsize=8, loc="left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
