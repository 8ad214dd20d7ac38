"""Style transfer on the Bandai-Namco dataset-2 styles: the classifier, what z carries, the generator.

    python experiments/transfer.py classifier [--run default]   # held-out accuracy + confusion of the style classifier
    python experiments/transfer.py probe                        # linear probes of the style label: from μ, from h
    python experiments/transfer.py eval [--run cpu] [--pairs 256] [--split test] [--drift-gain K] [--project] [--lock-feet L]
                                        [--trajectory-dial {code,path}] [--contact-dial {code,gait,timing}] [--slow-frames N]
        # eval_<split>[_<pairs>][_k<K>][_projected][_locked-<L>][_tj-path|_tj-anchored][_ct-gait|_ct-timing][_st-gait].json (code, the paper's dials, by default)
    python experiments/transfer.py dials [--run cpu] [--pairs 64] [--split test] [--lock-feet L] [the dials' options]
    python experiments/transfer.py lock-select [--run R] [--pairs 64]   # the foot lock's half-life and leash, validation
    python experiments/transfer.py feet [--run cpu] [--pairs 256] [--split test]   # Fv beside the feet's heights
    python experiments/transfer.py gait [--run cpu] [--pairs 256] [--split test] [--lock-feet L]   # gait by style; where Fv is
    python experiments/transfer.py root-path [--run cpu] [--pairs 256] [--split test]   # XZ from the hip and re-estimated from the body
    python experiments/transfer.py zswap [--run R] [--manifold W] [--pairs 256] [--split test] [--drift-gain K]
        # the z-swap alone, through R's manifold or W: zswap/zswap_<split>[_<pairs>][_k<K>][_manifold-<name>].json
    python experiments/transfer.py bundle [--run cpu]          # export both into the package with their cards
    python experiments/transfer.py recard [--run R] [--trajectory-dial path] [--contact-dial timing]   # the bundled generator's card from R's eval_test.json

Training (resumable, each a committed CLI command; logs in runs/):

    jaxcontact train-style-classifier --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 --workdir runs/classifier/default
    jaxcontact train-transfer --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 --config cpu --workdir runs/transfer/cpu

Results go to experiments/results/transfer/<study>/. Pairs come from the test takes of the manifold's split
(dataset 2, content and style of different labels, seed 0); ``--split val`` uses the validation takes
(what choices are made on). Evaluations are compared at 64 validation and 256 test pairs; another count
goes to its own file. Models trained on Bandai-Namco data are CC BY-NC 4.0.
"""

import argparse
import time
from pathlib import Path

import numpy as np
from common import RUNS, bandai_folders, record_run, run_dir, workdir_or_bundled, write_json

from jaxcontact import datasets as D
from jaxcontact.cli import CONTACT_DIALS, STYLE_DIALS, TRAJECTORY_DIALS  # the library's, kept light for the parser


def _dataset():
    return D.build_dataset(bandai_folders(), D.DatasetConfig())


def cmd_classifier(args):
    from jaxcontact.classifier import evaluate_classifier, load

    ds = _dataset()
    model = load(RUNS / "classifier" / args.run)
    out = {"command": f"python experiments/transfer.py classifier --run {args.run}",
           "trained_by": f"jaxcontact train-style-classifier --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 "
                         f"--workdir runs/classifier/{args.run}",
           "step": model.info.get("step")}
    for split in ("val", "test"):
        out[split] = evaluate_classifier(model, ds, split)
        r = out[split]
        print(f"{split}: clips {r['clip_accuracy']:.3f} ({r['clips']}), windows {r['window_accuracy']:.3f} ({r['windows']})")
        for lab, row in zip(r["labels"], r["confusion"]):
            print(f"  {lab:10s} {row}")
    write_json(run_dir("transfer", f"classifier-{args.run}") / "result.json", out)
    record_run("transfer", f"classifier-{args.run}", model="style classifier", status="trained",
               command=out["trained_by"], headline=f"test clip accuracy {out['test']['clip_accuracy']:.3f}, "
                                                   f"windows {out['test']['window_accuracy']:.3f}")


def _probe(train_x, train_y, test_x, test_y, classes, steps=1500, lr=1e-2, l2=1e-3):
    """Multinomial logistic regression (a linear probe), standardised inputs, Adam; test accuracy."""
    import jax
    import jax.numpy as jnp
    import optax

    mu, sd = train_x.mean(0), train_x.std(0) + 1e-6
    xt, xe = (train_x - mu) / sd, (test_x - mu) / sd
    w = {"W": jnp.zeros((xt.shape[1], classes)), "b": jnp.zeros(classes)}
    tx = optax.adam(lr)
    st = tx.init(w)

    @jax.jit
    def step(w, st):
        def loss(w):
            lg = xt @ w["W"] + w["b"]
            return jnp.mean(optax.softmax_cross_entropy_with_integer_labels(lg, train_y)) + l2 * jnp.sum(w["W"] ** 2)

        g = jax.grad(loss)(w)
        up, st = tx.update(g, st)
        return optax.apply_updates(w, up), st

    for _ in range(steps):
        w, st = step(w, st)
    acc = lambda x, y: float(np.mean(np.argmax(np.asarray(x @ w["W"] + w["b"]), -1) == y))  # noqa: E731
    return acc(xt, train_y), acc(xe, test_y)


def cmd_probe(args):
    import jax

    from jaxcontact.classifier import labelled_clips
    from jaxcontact.manifold import encode, load

    ds = _dataset().with_validation(0.1, 1)
    m = load()
    enc = jax.jit(lambda x: encode(m, x)[0])
    rng = np.random.default_rng(0)
    feats = {}
    for split, n in (("train", 4000), ("test", 1500)):
        clips, y, labels = labelled_clips(ds, split, "dataset-2")
        lab = np.full(ds.num_clips, -1)
        lab[clips] = y
        starts = ds.window_starts(split)
        starts = starts[lab[starts[:, 0]] >= 0]
        pick = starts[rng.choice(len(starts), size=min(n, len(starts)), replace=False)]
        b = ds.gather(pick)
        mu = np.concatenate([np.asarray(enc(b["features"][k : k + 256])) for k in range(0, len(pick), 256)])
        h = b["hip"]
        hip_stats = np.concatenate([h.reshape(len(h), -1), h.mean(1), h.std(1)], axis=1)
        feats[split] = (mu.reshape(len(mu), -1), hip_stats, lab[pick[:, 0]])
    out = {"command": "python experiments/transfer.py probe", "labels": list(labels),
           "windows": {"train": int(len(feats["train"][2])), "test": int(len(feats["test"][2]))}}
    for name, k in (("mu", 0), ("hip", 1)):
        tr, te = _probe(feats["train"][k], feats["train"][2], feats["test"][k], feats["test"][2], len(labels))
        out[name] = {"train_accuracy": tr, "test_accuracy": te}
        print(f"linear probe from {name}: train {tr:.3f}, held-out test windows {te:.3f}")
    out["chance"] = float(np.max(np.bincount(feats["test"][2])) / len(feats["test"][2]))
    write_json(run_dir("transfer", "probe") / "result.json", out)


def _load(run, classifier="default", manifold=None, drift_gain=None, args=None):
    """The generator and classifier of those runs (their workdirs, or the bundled files exported from them);
    ``manifold``: decode through this manifold (a workdir or a file) instead of the one the generator was
    trained with; ``drift_gain``: reconstruct at this gain (None: the manifold's own); ``args``: a command
    line whose ``--trajectory-dial``, ``--contact-dial`` and ``--slow-frames`` set the generator's dials (the
    paper's ``code`` unless it names a departure, whether the generator comes from its workdir or
    from the bundled file, which carries the departures: the same command gives the same numbers either way)."""
    from jaxcontact.classifier import DEFAULT_CLASSIFIER
    from jaxcontact.classifier import load as load_clf
    from jaxcontact.manifold import load as load_manifold
    from jaxcontact.transfer import DEFAULT_TRANSFER, load

    m = None if manifold is None else load_manifold(manifold)
    model = load(workdir_or_bundled("transfer", run, DEFAULT_TRANSFER), manifold=m)
    model = model.with_rules(model.rules.replace(drift_gain=drift_gain))
    if args is not None:
        model = model.with_dials(getattr(args, "trajectory_dial", None) or "code", getattr(args, "contact_dial", None) or "code",
                                 getattr(args, "slow_frames", None) or 31, getattr(args, "style_dial", None) or "code")
    return model, load_clf(workdir_or_bundled("classifier", classifier, DEFAULT_CLASSIFIER))


def _manifold_tag(path) -> str:
    """A manifold's name in file names: a file's stem, a workdir's whole name (which may hold a dot, as in
    ``sequence-cpu-prior-rows-0.25``)."""
    p = Path(path)
    return p.stem if p.suffix == ".msgpack" else p.name


def _variant(args) -> tuple[str, str]:
    """(command-line flags, file-name suffix) of the options that change what an evaluation measures."""
    flags, suffix = "", ""
    if getattr(args, "drift_gain", None) is not None:
        flags, suffix = flags + f" --drift-gain {args.drift_gain:g}", suffix + f"_k{args.drift_gain:g}"
    if getattr(args, "manifold", None) is not None:
        flags, suffix = flags + f" --manifold {args.manifold}", suffix + f"_manifold-{_manifold_tag(args.manifold)}"
    if getattr(args, "project", False):
        flags, suffix = flags + " --project", suffix + "_projected"
    if getattr(args, "lock_feet", None) is not None:
        flags, suffix = flags + f" --lock-feet {args.lock_feet}", suffix + f"_locked-{args.lock_feet.replace('|', '-or-')}"
    # the dials: files without their suffix are of the paper's rules ("code"), as every file written before the
    # departures existed is
    frames = getattr(args, "slow_frames", None) or 31
    n = "" if frames == 31 else str(frames)
    departed = False
    for which, tag in (("trajectory", "tj"), ("contact", "ct"), ("style", "st")):
        dial = getattr(args, f"{which}_dial", None) or "code"
        if dial != "code":
            flags, suffix, departed = flags + f" --{which}-dial {dial}", suffix + f"_{tag}-{dial}{n}", True
    if n and departed:
        flags += f" --slow-frames {frames}"
    return flags, suffix


def cmd_eval(args):
    from jaxcontact.evaluation.transfer import evaluate_transfer

    ds = _dataset()
    model, clf = _load(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = _variant(args)
    t0 = time.time()
    res = evaluate_transfer(model, clf, ds, split=args.split, pairs=args.pairs, seed=args.seed, project=args.project,
                            lock=args.lock_feet)
    res["seconds"] = round(time.time() - t0, 1)
    res["command"] = f"python experiments/transfer.py eval --run {args.run} --pairs {args.pairs} --split {args.split}" + flags
    res["step"] = model.info.get("step")
    name = f"eval_{args.split}{_pairs_suffix(args)}{suffix}"
    write_json(run_dir("transfer", args.run) / f"{name}.json", res)
    for exp in ("style", "contact", "trajectory"):
        for f, r in res[exp].items():
            print(f"{exp:10s} {f}: " + "  ".join(f"{k} {v:.3f}" for k, v in r.items() if isinstance(v, float)))
    print("zswap     1.0: " + "  ".join(f"{k} {v:.3f}" for k, v in res["zswap"].items() if isinstance(v, float)))


def cmd_zswap(args):
    """The z-swap alone (no generator: the style motion's μ decoded with the content's hip) on the usual
    pairs, through the generator's manifold or another (``--manifold``, a workdir or a file): what that
    manifold gives by itself, whatever generator is trained through it. The generator named by ``--run``
    only carries the manifold; none of its outputs are computed."""
    from jaxcontact.evaluation.transfer import evaluate_transfer

    ds = _dataset()
    model, clf = _load(args.run, manifold=args.manifold, drift_gain=args.drift_gain)
    flags, suffix = _variant(args)
    t0 = time.time()
    res = evaluate_transfer(model, clf, ds, split=args.split, pairs=args.pairs, seed=args.seed, experiments=())
    out = {"command": f"python experiments/transfer.py zswap --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "manifold": args.manifold or f"the one {args.run} was trained with",
           **{k: res[k] for k in ("pairs", "split", "seed", "mode", "drift_gain", "window", "labels")},
           "zswap": res["zswap"], "seconds": round(time.time() - t0, 1)}
    print("zswap: " + "  ".join(f"{k} {v:.3f}" for k, v in res["zswap"].items() if isinstance(v, float)))
    write_json(run_dir("transfer", "zswap") / f"zswap_{args.split}{_pairs_suffix(args)}{suffix}.json", out)


def cmd_dials(args):
    """Each dial from 0 to 1 in steps of 0.25 with the other two at 0: its own quantity and the other two."""
    from jaxcontact.evaluation.transfer import dial_sweep, draw_pairs

    ds = _dataset()
    model, clf = _load(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = _variant(args)
    P = draw_pairs(ds, args.split, args.pairs, args.seed, labels=clf.labels)
    out = {"command": f"python experiments/transfer.py dials --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "pairs": args.pairs, "split": args.split, "note": "the contact and trajectory motion is the style motion"}
    out |= dial_sweep(model, clf, ds.gather(P["content"]), ds.gather(P["style"]), P["style_label"],
                      eps=(ds.config.eps_v, ds.config.eps_h), lock=args.lock_feet)
    for dial in ("style", "contact", "trajectory"):
        for q in out[dial]:
            print(f"{dial:10s} {q['weight']:.2f}: " + "  ".join(f"{k} {v:.3f}" for k, v in q.items() if isinstance(v, float) and k != "weight"))
    write_json(run_dir("transfer", args.run) / f"dials_{args.split}{_pairs_suffix(args, 64)}{suffix}.json", out)


def cmd_root_path(args):
    """XZ read three ways: from the output's hip signal (the root path the animation is placed along, what
    the evaluation reports); from the animation's hip joint on the ground against the reference motion's
    (the paper's "ground-projected hip trajectories"; velocity-based reconstruction integrates every joint,
    the hip joint included, so it can leave the placed path); and from the hip signal re-estimated from the
    animated body on each 2 s window, as reading the written file back would. The content's own windows
    reconstructed the same way give the last two readings' own error."""
    import jax
    import jax.numpy as jnp

    from jaxcontact.manifold import model as mm
    from jaxcontact.manifold.model import animation_encoding
    from jaxcontact.metrics import trajectory_error
    from jaxcontact.evaluation.transfer import _path, draw_pairs, run_windows

    ds = _dataset()
    model, clf = _load(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = _variant(args)
    P = draw_pairs(ds, args.split, args.pairs, args.seed, labels=clf.labels)
    c, s_ = ds.gather(P["content"]), ds.gather(P["style"])
    m = model.manifold
    reenc = jax.jit(lambda f, h: animation_encoding(m, f, h).hip)

    def hips(feats, hip):
        return np.concatenate([np.asarray(reenc(jnp.asarray(feats[i:i + 32]), jnp.asarray(hip[i:i + 32])))
                               for i in range(0, len(hip), 32)])

    def dist(a, b):
        return float(np.mean([trajectory_error(*_path(x), *_path(y))[0] for x, y in zip(a, b)]))

    def hip_joint(feats, hip):  # the hip joint on the ground as the motion has it (rotation mode places the
        # joints' positions along the hip, as the data are)
        return np.asarray(mm.animate(m, jnp.asarray(feats), jnp.asarray(hip), rules=m.rules.replace(mode="rotation")))[..., 0, :][..., [0, 2]]

    def joint_dist(a, b):  # both from the same start, as the paths are
        return float(np.mean(np.linalg.norm((a - a[:, :1]) - (b - b[:, :1]), axis=-1)))

    ch, cf = np.asarray(c["hip"]), np.asarray(c["features"])
    content_joint = hip_joint(cf, ch)
    real = mm.animate(m, jnp.asarray(cf), jnp.asarray(ch))
    out = {"command": f"python experiments/transfer.py root-path --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "pairs": args.pairs, "split": args.split,
           "content_reestimated_cm": dist(hips(cf, ch), ch),
           "content_hip_joint_cm": joint_dist(np.asarray(real)[..., 0, :][..., [0, 2]], content_joint)}
    print(f"the content's own windows reconstructed: hip joint {out['content_hip_joint_cm']:.2f} cm from the data's, "
          f"re-estimated hip path {out['content_reestimated_cm']:.2f} cm from their hip's")
    sh, sf = np.asarray(s_["hip"]), np.asarray(s_["features"])
    for exp, w, ref, ref_joint in (("style 1.0", (1.0, 0.0, 0.0), ch, content_joint),
                                   ("contact 1.0", (1.0, 1.0, 0.0), ch, content_joint),
                                   ("trajectory 1.0", (1.0, 0.0, 1.0), sh, hip_joint(sf, sh))):
        res = run_windows(model, clf, c, s_, w, eps=(ds.config.eps_v, ds.config.eps_h))
        H = np.stack([o["hip"] for o in res])
        R = hips(np.stack([o["features"] for o in res]), H)
        J = np.stack([o["positions"][:, 0, :] for o in res])[..., [0, 2]]
        out[exp] = {"xz_cm_from_hip": dist(H, ref), "xz_cm_hip_joint": joint_dist(J, ref_joint),
                    "xz_cm_reestimated": dist(R, ref), "reestimated_vs_hip_cm": dist(R, H)}
        print(f"{exp:15s} XZ from the hip signal {out[exp]['xz_cm_from_hip']:.2f} cm, from the animated hip joint "
              f"{out[exp]['xz_cm_hip_joint']:.2f} cm, re-estimated from the body {out[exp]['xz_cm_reestimated']:.2f} cm")
    write_json(run_dir("transfer", args.run) / f"root_path_{args.split}{_pairs_suffix(args)}{suffix}.json", out)


LOCK_GRID = {"half_life": (2.0, 4.0, 8.0), "radius_cm": (None, 5.0)}


def _lock_per_pair(model, clf, ds, pairs, seed):
    """Style 1.0 on the validation pairs, per pair: how many outputs skate more with the default lock on
    f_δ(H) than without it, and the largest rise (Fv in cm per frame, the feet on the model's floor)."""
    from jaxcontact.evaluation.transfer import draw_pairs, pair_skating, run_pairs

    P = draw_pairs(ds, "val", pairs, seed, labels=clf.labels)
    feet = model.manifold.feet()
    plain = pair_skating(run_pairs(model, clf, ds, P, (1.0, 0.0, 0.0)), feet)[0]
    locked = pair_skating(run_pairs(model, clf, ds, P, (1.0, 0.0, 0.0), lock="fdelta"), feet)[0]
    rise = locked - plain
    out = {"pairs": int(len(plain)), "locked_skates_more": int(np.sum(rise > 1e-4)), "largest_rise": float(rise.max()),
           "largest_fall": float(-rise.min()), "median_change": float(np.median(rise))}
    print("per pair: " + "  ".join(f"{k} {v}" for k, v in out.items()))
    return out


def _lock_pull_on_real_windows(model, ds, pairs, seed):
    """How far the lock pulls real motion: the content windows of the validation pairs, reconstructed as the
    outputs are and locked on their own contact labels at the default half-life, for each leash of the grid
    (and 2 cm): the legs' joints' displacement (mean, 99th percentile, max, cm), the share of frames with a
    knee straighter than 2°, and Fv before and after."""
    import jax.numpy as jnp

    from jaxcontact.manifold import model as mm
    from jaxcontact.metrics import foot_skating
    from jaxcontact.representation.footlock import HALF_LIFE, leg_chains
    from jaxcontact.evaluation.transfer import draw_pairs

    m = model.manifold
    w = ds.gather(draw_pairs(ds, "val", pairs, seed)["content"])
    lq, root, gp = mm._reconstructed(m, jnp.asarray(w["features"]), jnp.asarray(w["hip"]), None, None, "velocity", None)
    legs = leg_chains(m.skeleton, m.feet())
    joints = sorted({j for leg in legs for j in leg[:3]} | {leg[3] for leg in legs})
    fv = lambda g: float(np.mean([foot_skating(np.asarray(x)[:, list(m.feet())]) for x in g]))  # noqa: E731

    def straight(g):
        out = []
        for up, kn, an, _ in legs:
            a, b = g[..., kn, :] - g[..., up, :], g[..., an, :] - g[..., kn, :]
            cos = (a * b).sum(-1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
            out.append(np.degrees(np.arccos(np.clip(cos, -1, 1))) < 2.0)
        return float(np.mean(out))

    gp0 = np.asarray(gp)
    rows = [{"radius_cm": "unlocked", "straight_knee_share": straight(gp0), "fv": fv(gp0)}]
    for r in (None, 5.0, 2.0):
        gp1 = np.asarray(mm.lock(m, lq, root, jnp.asarray(w["contacts"], bool), HALF_LIFE, r)[1])
        d = np.linalg.norm(gp1 - gp0, axis=-1)[..., joints]
        rows.append({"radius_cm": r, "leg_move_mean_cm": float(d.mean()), "leg_move_p99_cm": float(np.percentile(d, 99)),
                     "leg_move_max_cm": float(d.max()), "straight_knee_share": straight(gp1), "fv": fv(gp1)})
    for row in rows:
        print("real windows: " + "  ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
    return {"what": "the pairs' content windows locked on their own contact labels", "rows": rows}


def cmd_lock_select(args):
    """Style transfer at 1.0 with the feet locked on f_δ(H) (the IK post-process of the paper's Table 4, not
    its method), over a grid of the lock's half-life and leash, on validation pairs: how much each setting
    moves Fv, SA, FMD and the contacts, beside the unlocked output and the footlock module's defaults; then
    the defaults with the other contact sources (the output's own labels, either, the content's)."""
    from jaxcontact.representation.footlock import HALF_LIFE, RADIUS_CM
    from jaxcontact.evaluation.transfer import evaluate_transfer

    ds = _dataset()
    model, clf = _load(args.run)
    keys = ("sa", "fmd", "contact_precision", "contact_recall", "xz_cm", "foot_skating", "foot_skating_data")
    rows = []
    settings = [None] + [("fdelta", h, r) for h in LOCK_GRID["half_life"] for r in LOCK_GRID["radius_cm"]]
    settings += [(src, HALF_LIFE, RADIUS_CM) for src in ("self", "fdelta|self", "content")]
    for lock in settings:
        r = evaluate_transfer(model, clf, ds, split="val", pairs=args.pairs, seed=args.seed, experiments=("style",),
                              factors=(1.0,), lock=lock)["style"]["1.0"]
        row = {"on": None if lock is None else lock[0], "half_life": None if lock is None else lock[1],
               "radius_cm": None if lock is None else lock[2],
               "locked": lock is not None, **{k: r[k] for k in keys}, "fv_ratio": r["foot_skating"] / r["foot_skating_data"]}
        rows.append(row)
        print("  ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
    out = {"command": f"python experiments/transfer.py lock-select --run {args.run} --pairs {args.pairs}",
           "split": "val", "pairs": args.pairs, "experiment": "style 1.0",
           "defaults": {"half_life": HALF_LIFE, "radius_cm": RADIUS_CM}, "rows": rows,
           "real_windows": _lock_pull_on_real_windows(model, ds, args.pairs, args.seed),
           "per_pair": _lock_per_pair(model, clf, ds, args.pairs, args.seed),
           "note": "a post-process the paper compares against, not its method; the defaults were set before this "
                   "grid was run (the leash from the pull it puts on real validation windows locked on their own "
                   "labels), and the grid is for how much the numbers depend on them"}
    write_json(run_dir("transfer", args.run) / f"lock_select_val{'' if args.pairs == 64 else f'_{args.pairs}'}.json", out)


def cmd_per_style(args):
    """SA of style transfer at 1.0 and of the z-swap, by the style motion's label, on the eval pairs, with
    each label's foot skating (Fv of the outputs, and of the content windows reconstructed as the data's)."""
    from jaxcontact.evaluation.transfer import draw_pairs, pair_skating, run_windows

    ds = _dataset()
    model, clf = _load(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = _variant(args)
    P = draw_pairs(ds, args.split, args.pairs, args.seed, labels=clf.labels)
    lab = np.asarray(P["style_label"])
    out = {"command": f"python experiments/transfer.py per-style --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "pairs": args.pairs, "split": args.split}
    for name, zswap in (("style_1.0", False), ("zswap", True)):
        res = run_windows(model, clf, ds.gather(P["content"]), ds.gather(P["style"]), (1.0, 0.0, 0.0), zswap=zswap)
        pred = np.array([int(np.argmax(r["logits"])) for r in res])
        fv, fd = pair_skating(res, model.manifold.feet())
        out[name] = {"sa": float(np.mean(pred == lab)), "foot_skating": float(fv.mean()), "foot_skating_data": float(fd.mean()),
                     "by_style": {clf.labels[k]: {"right": int(np.sum((pred == lab) & (lab == k))), "pairs": int(np.sum(lab == k)),
                                                  "foot_skating": float(fv[lab == k].mean()) if np.any(lab == k) else None,
                                                  "foot_skating_data": float(fd[lab == k].mean()) if np.any(lab == k) else None}
                                  for k in range(len(clf.labels))}}
        print(name, f"SA {out[name]['sa']:.3f}  Fv {out[name]['foot_skating'] / out[name]['foot_skating_data']:.2f}x",
              {k: f"{v['right']}/{v['pairs']} Fv {v['foot_skating'] / v['foot_skating_data']:.2f}x"
               for k, v in out[name]["by_style"].items() if v["pairs"]})
    write_json(run_dir("transfer", args.run) / f"per_style_{args.split}{_pairs_suffix(args)}{suffix}.json", out)


def cmd_feet(args):
    """Where the feet are, style transfer at 1.0 against the content (the data), on the eval pairs: Fv, the
    heights of the four foot joints, the share of frames with one below Fv's 2.5 cm, and the median height
    of a leg's lowest joint on the content's stance frames. A lower Fv with feet hovering above 2.5 cm is
    not less skating."""
    from jaxcontact.metrics import foot_skating
    from jaxcontact.evaluation.transfer import draw_pairs

    ds = _dataset()
    model, clf = _load(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = _variant(args)
    P = draw_pairs(ds, args.split, args.pairs, args.seed, labels=clf.labels)
    content, style = ds.gather(P["content"]), ds.gather(P["style"])
    feet = list(model.manifold.feet())
    stance = np.asarray(content["contacts"]).astype(bool)
    out = {"command": f"python experiments/transfer.py feet --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "pairs": args.pairs, "split": args.split, "feet": feet,
           "note": "output: D(z, H) of the generator; output_z_on_content_hip: its z decoded along the content's own hip; "
                   "manifold_reconstruction: E(M_c) decoded along h_c; zswap: E(M_s) decoded along h_c; data: the content; "
                   "output_feet_locked: the output with its feet locked by IK on f_δ(H) (a post-process, not the paper's)"}
    for name, p in _feet_positions(model, content, style, feet).items():
        h = p[..., 1]
        out[name] = {"foot_skating": float(np.mean([foot_skating(x) for x in p])),
                     "height_percentiles_cm": dict(zip(("5", "25", "50"), np.percentile(h, [5, 25, 50]).round(3).tolist())),
                     "frames_with_a_foot_joint_below_2.5cm": float(np.mean(h.min(-1) < 2.5)),
                     "stance_lowest_joint_median_cm": [float(np.median(h[..., 2 * k:2 * k + 2].min(-1)[stance[..., k]]))
                                                       for k in range(2)]}
        print(name, out[name])
    write_json(run_dir("transfer", args.run) / f"feet_{args.split}{suffix}.json", out)


def _step_length(positions, ankles):
    """Per window: the 90th percentile over frames of the horizontal distance between the two ankles (cm),
    ``positions (N, T, J, 3)`` in any frame turned about the vertical (the root frame or the world)."""
    d = positions[..., ankles[0], :] - positions[..., ankles[1], :]
    return np.percentile(np.hypot(d[..., 0], d[..., 2]), 90, axis=-1)


def _speed(hip, fps):
    """Mean ground speed (cm/s) of hip signals ``(..., F, 3)`` (v_x, v_z in cm per frame, ω)."""
    return float(np.mean(np.hypot(hip[..., 0], hip[..., 1])) * fps)


def _fv_by_phase(positions, stance, legs):
    """``metrics.foot_skating_by_contact`` of each window: ``positions (N, T, K, 3)``, ``stance (N, T, 2)`` →
    two arrays ``(N,)``, the part on contact frames and the part in the air."""
    from jaxcontact.metrics import foot_skating_by_contact

    parts = np.array([foot_skating_by_contact(p, c, legs) for p, c in zip(positions, stance)])
    return parts[:, 0], parts[:, 1]


def _swing_clearance(positions, stance):
    """Per window: the median over frames where a leg is not in contact of its lowest foot joint's height
    (cm), ``positions (N, T, 4, 3)`` of the two legs' foot joints in ``manifold.feet()``'s order."""
    low = np.minimum(positions[..., 0::2, 1], positions[..., 1::2, 1])  # (N, T, 2): each leg's lowest joint
    swing = ~np.asarray(stance, bool)
    return np.array([np.median(lo[sw]) if np.any(sw) else np.nan for lo, sw in zip(low, swing)])


def cmd_gait(args):
    """Gait by style label: in the data (dataset-2 clips of the training takes, whole clips), walking speed,
    cadence (contact onsets per second per leg), stride (speed over cadence), stance share, hip height and
    step length; then on the eval pairs, style transfer at 1.0 and the z-swap, each output's step length and
    Fv (over its content's reconstructed, as pair_skating gives them), by the style motion's label and by
    whether the classifier reads that label, with Fv split into the frames where the content's leg is in
    contact and the rest (``--lock-feet``: the outputs, not the z-swap, with their feet locked by IK)."""
    import jax

    from jaxcontact.manifold import model as mm
    from jaxcontact.metrics import contact_events
    from jaxcontact.representation.prepare import FPS as fps
    from jaxcontact.transfer import CONFIGS
    from jaxcontact.evaluation.transfer import draw_pairs, pair_skating, run_windows

    ds = _dataset()
    model, clf = _load(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = _variant(args)
    names = list(model.manifold.skeleton.names)
    feet = list(model.manifold.feet())
    ankles = (feet[0], feet[2])  # each leg's first foot joint
    out = {"command": f"python experiments/transfer.py gait --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "ankles": [names[a] for a in ankles], "data": {}}
    split = CONFIGS["cpu"]
    train = ds.with_validation(split.validation_fraction, split.validation_seed)  # the generator's training takes
    for c in train.clip_ids("train"):
        src = ds.sources[c]
        if not src.take.startswith("dataset-2") or src.style not in clf.labels:
            continue
        sl = ds.clip_slice(c)
        h, ct, f = ds.hip[sl], ds.contacts[sl].astype(int), ds.features[sl]
        speed = _speed(h, fps)
        touch_downs = sum(kind == 1 for _, kind, _ in contact_events(ct))
        cadence = float(touch_downs / ct.shape[1] / (len(h) / fps))
        step = float(_step_length(f[None, :, :, 0:3], ankles)[0])
        row = out["data"].setdefault(src.content, {}).setdefault(src.style, {"clips": 0, "values": []})
        row["clips"] += 1
        row["values"].append([speed, cadence, speed / max(cadence, 1e-6), float(ct.mean()), float(f[:, 0, 1].mean()), step])
    keys = ("speed_cm_s", "cadence_per_s", "stride_cm", "stance_share", "hip_height_cm", "step_length_cm")
    for content, rows in out["data"].items():
        for style, row in rows.items():
            v = np.asarray(row.pop("values"))
            row.update({k: float(np.median(v[:, i])) for i, k in enumerate(keys)})
            print(f"data {content:16s} {style:10s}", {k: round(row[k], 2) for k in keys}, row["clips"], "clips")
    P = draw_pairs(ds, args.split, args.pairs, args.seed, labels=clf.labels)
    lab = np.asarray(P["style_label"])
    content, style = ds.gather(P["content"]), ds.gather(P["style"])
    step_content, step_style = _step_length(content["features"][..., 0:3], ankles), _step_length(style["features"][..., 0:3], ankles)
    legs = [0, 0, 1, 1]  # the feet joints' legs, in manifold.feet()'s order
    # the style motions themselves, animated as the outputs are, split by their own contacts
    style_pos = np.asarray(jax.jit(mm.animate)(model.manifold, style["features"], style["hip"]))[..., feet, :]
    style_st, style_sw = _fv_by_phase(style_pos, style["contacts"], legs)
    style_clear = _swing_clearance(style_pos, style["contacts"])
    for name, zswap in (("style_1.0", False), ("zswap", True)):
        res = run_windows(model, clf, content, style, (1.0, 0.0, 0.0), zswap=zswap, lock=None if zswap else args.lock_feet)
        right = np.array([int(np.argmax(r["logits"])) for r in res]) == lab
        fv, fd = pair_skating(res, feet)
        pos = np.stack([r["positions"] for r in res])
        step = _step_length(pos, ankles)
        out_st, out_sw = _fv_by_phase(pos[..., feet, :], content["contacts"], legs)
        real_pos = np.stack([r["real_positions"] for r in res])[..., feet, :]
        real_st, real_sw = _fv_by_phase(real_pos, content["contacts"], legs)
        out_clear, real_clear = _swing_clearance(pos[..., feet, :], content["contacts"]), _swing_clearance(real_pos, content["contacts"])
        by = {}
        for k, label in enumerate(clf.labels):
            sel = lab == k
            if not np.any(sel):
                continue
            row = {"pairs": int(sel.sum()), "right": int(np.sum(right & sel)),
                   "step_length_cm": {"content": float(np.median(step_content[sel])), "style_motion": float(np.median(step_style[sel]))}}
            for part, m in (("read_right", sel & right), ("read_wrong", sel & ~right)):
                if np.any(m):
                    row["step_length_cm"][f"output_{part}"] = float(np.median(step[m]))
                    row[f"fv_over_content_{part}"] = float(fv[m].mean() / fd[m].mean())
            row["fv_on_content_stance_swing"] = {"output": [float(out_st[sel].mean()), float(out_sw[sel].mean())],
                                                  "content_reconstructed": [float(real_st[sel].mean()), float(real_sw[sel].mean())],
                                                  "style_motion_own_contacts": [float(style_st[sel].mean()), float(style_sw[sel].mean())]}
            row["swing_clearance_cm"] = {"output": float(np.nanmean(out_clear[sel])), "content_reconstructed": float(np.nanmean(real_clear[sel])),
                                         "style_motion_own_contacts": float(np.nanmean(style_clear[sel]))}
            row["speed_cm_s"] = {"content": _speed(content["hip"][sel], fps), "style_motion": _speed(style["hip"][sel], fps)}
            by[label] = row
            print(name, f"{label:10s} {row['right']:3d}/{row['pairs']:3d}", row)
        out[name] = {"sa": float(right.mean()), "by_style": by}
    write_json(run_dir("transfer", args.run) / f"gait_{args.split}{_pairs_suffix(args)}{suffix}.json", out)


def _feet_positions(model, content, style, feet, batch=32):
    """Foot-joint positions, animated as the evaluation animates its outputs, of the generator's output
    (style 1, the other dials 0), of that output with its feet locked on f_δ(H) (the footlock defaults), of its
    z decoded along the content's hip, of the manifold's own
    reconstruction of the content, of the z-swap and of the content itself."""
    import jax
    import jax.numpy as jnp

    from jaxcontact.fdelta import predict
    from jaxcontact.manifold import model as mm
    from jaxcontact.transfer import transfer

    @jax.jit
    def run(model, cf, ch, sf, sh):
        m = model.manifold
        g = jax.vmap(lambda a, b, c, d: transfer(model, (a, b), (c, d)))(cf, ch, sf, sh)
        ft = lambda x, h: mm.animate(m, x, h)[..., jnp.asarray(feet), :]  # noqa: E731
        decode = lambda lat: ft(mm.per_joint(m, mm.decode(m, lat, ch)), ch)  # noqa: E731
        held = predict(model.fdelta, g.hip)
        locked = mm.animate(m, g.features, g.hip, lock_contacts=held)[..., jnp.asarray(feet), :]
        return {"output": ft(g.features, g.hip), "output_feet_locked": locked, "data": ft(cf, ch),
                "output_z_on_content_hip": decode(g.z), "manifold_reconstruction": decode(mm.encode(m, cf, ch)[0]),
                "zswap": decode(mm.encode(m, sf, sh)[0])}

    n = len(content["hip"])
    parts = []
    for k in range(0, n, batch):
        idx = np.minimum(np.arange(k, k + batch), n - 1)  # one shape: the last batch repeats its last pair
        got = run(model, *(jnp.asarray(d[key][idx]) for d in (content, style) for key in ("features", "hip")))
        parts.append({key: np.asarray(v)[: min(batch, n - k)] for key, v in got.items()})
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}


# what a generator's card carries of its test evaluation
HELD_OUT_KEYS = ("style", "contact", "trajectory", "zswap", "pairs", "split", "mode", "drift_gain", "trajectory_dial",
                 "contact_dial", "slow_frames")  # the last three only in evaluations made since those dials existed


def cmd_bundle(args):
    """Export the generator and the classifier into the package with their model cards, then record the
    numbers the test suite re-checks on its small subset of held-out takes."""
    import subprocess

    from common import LICENCE, ROOT

    models = ROOT / "jaxcontact" / "data" / "models"
    _, suffix = _variant(args)
    ev = json_load(run_dir("transfer", args.run) / f"eval_test{suffix}.json")
    run_cfg = json_load(RUNS / "transfer" / args.run / "config.json")
    through = ("the bundled manifold" if args.manifold is None else
               f"the manifold {Path(args.manifold).name} (its card says how it was made)")
    clf_res = json_load(run_dir("transfer", f"classifier-{args.classifier}") / "result.json")
    cards = {
        "transfer": {"trained_on": "Bandai-Namco dataset 2 training split (the manifold's training takes, its "
                                   f"validation takes left out), with {through} and the bundled f_δ frozen",
                     "licence": LICENCE, "config": run_cfg["config"],  # the loss weights come with the model's info
                     "command": _train_commands(args.run),
                     "held_out": {k: ev[k] for k in HELD_OUT_KEYS if k in ev},
                     "evaluated_by": ev["command"],
                     **({} if args.manifold is None else {"manifold_made_by": json_load(
                         Path(args.manifold).with_suffix(".json"))["info"]["command"]})},
        "style-classifier": {"trained_on": "Bandai-Namco dataset 2 training split (validation takes left out)",
                             "licence": LICENCE, "command": clf_res["trained_by"],
                             "held_out": {k: clf_res["test"][k] for k in ("clip_accuracy", "window_accuracy", "clips",
                                                                          "windows", "labels", "confusion")}},
    }
    exports = [("transfer", RUNS / "transfer" / args.run, models / "transfer_bandai.msgpack")]
    if (RUNS / "classifier" / args.classifier).is_dir():  # otherwise the bundled classifier is that run's already
        exports.append(("style-classifier", RUNS / "classifier" / args.classifier, models / "style_classifier_bandai.msgpack"))
    for kind, ckpt, out in exports:
        card = run_dir("transfer", args.run if kind == "transfer" else f"classifier-{args.classifier}") / "card.json"
        write_json(card, cards[kind])
        named = ["--manifold", str(args.manifold)] if kind == "transfer" and args.manifold is not None else []
        if kind == "transfer" and args.drift_gain is not None:  # the gain its numbers were measured at
            named += ["--drift-gain", f"{args.drift_gain:g}"]
        for which in ("trajectory", "contact"):  # the dials its numbers were measured with
            if kind == "transfer" and getattr(args, f"{which}_dial") is not None:
                named += [f"--{which}-dial", getattr(args, f"{which}_dial")]
        subprocess.run(["jaxcontact", "export", kind, "--checkpoint", str(ckpt), "--card", str(card), "-o", str(out), *named],
                       check=True)
        record_run("transfer", card.parent.name, status=f"shipped as {out.relative_to(ROOT)}")
    record_reference()


def cmd_recard(args):
    """Re-write the bundled generator's model card from its run's current ``eval_test.json`` (after the
    evaluation itself changed; the parameters are not touched), with ``--trajectory-dial`` the dial its file
    carries too, then re-record the numbers the test suite re-checks."""
    import json

    from common import ROOT
    from jaxcontact.io.storage import atomic_write

    _, suffix = _variant(args)
    ev = json_load(run_dir("transfer", args.run) / f"eval_test{suffix}.json")
    held = {"held_out": {k: ev[k] for k in HELD_OUT_KEYS if k in ev},
            "evaluated_by": ev["command"]}
    card_path = run_dir("transfer", args.run) / "card.json"
    write_json(card_path, {**json_load(card_path), **held})
    bundled = ROOT / "jaxcontact" / "data" / "models" / "transfer_bandai.json"
    meta = json_load(bundled)
    if meta["info"].get("command") != json_load(card_path)["command"]:
        raise SystemExit(f"{bundled} was not exported from run {args.run}")
    meta["info"].update(held)
    for which in ("trajectory", "contact"):  # the dials the card's numbers were measured with
        if getattr(args, f"{which}_dial") is not None:
            meta["settings"]["rules"].update({f"{which}_dial": getattr(args, f"{which}_dial"), "slow_frames": 31})
    atomic_write(bundled, json.dumps(meta).encode())
    record_reference()


def _train_commands(run):
    """The commands that trained ``runs/transfer/<run>``: its own and, for a run continued from another
    (``--init-from``), those of the run it started from first."""
    from jaxcontact.transfer.losses import LossWeights

    if not (RUNS / "transfer" / run / "config.json").is_file():  # a run no longer here: its card's chain
        return json_load(run_dir("transfer", run) / "card.json")["command"]
    cfg = json_load(RUNS / "transfer" / run / "config.json")
    t = cfg["train"]
    cmd = (f"jaxcontact train-transfer --data <mocap>/bandai-namco-1 <mocap>/bandai-namco-2 --config {cfg['config']} "
           f"--workdir runs/transfer/{run}")
    if cfg.get("manifold"):  # trained through another manifold than the bundled one
        cmd += f" --manifold {cfg['manifold']}"
    weights = "".join(f" --loss-weight {k}={v:g}" for k, v in cfg["weights"].items()
                      if k != "style_labels" and v != getattr(LossWeights(), k))
    weights += "".join(f" --loss-weight style.{label}={w:g}" for label, w in cfg["weights"].get("style_labels", []))
    # where a continued run started: ``init_from.path`` (``init_from_path`` in runs made before it)
    origin = cfg.get("init_from", {}).get("path") or cfg.get("init_from_path")
    if origin is None:  # the configuration's recipe, with what the command line changed
        from jaxcontact.transfer import CONFIGS

        own = CONFIGS[cfg["config"]].train
        flags = (("steps", "--steps"), ("learning_rate", "--learning-rate"), ("warmup_steps", "--warmup-steps"),
                 ("seed", "--seed"))
        return cmd + "".join(f" {flag} {t[k]:g}" for k, flag in flags if t[k] != getattr(own, k)) + weights
    steps = (f" --steps {t['steps']} --learning-rate {t['learning_rate']:g} --warmup-steps {t['warmup_steps']} "
             f"--seed {t['seed']}") + weights
    meta = Path(origin).with_suffix(".json")
    if Path(origin).suffix == ".msgpack" and meta.is_file():  # an exported file: the chain it was exported with
        return f"{json_load(meta)['info']['command']} && {cmd} --init-from {origin}{steps}"
    parent = Path(origin).name  # a workdir
    return f"{_train_commands(parent)} && {cmd} --init-from runs/transfer/{parent}{steps}"


def _pairs_suffix(args, compared_at=None) -> str:
    """The file-name part for a pair count other than the one every run is compared at (``compared_at``; by
    default 64 on val, 256 on test, as the evaluations are; the dials: 64 on both)."""
    usual = {"val": 64, "test": 256}[args.split] if compared_at is None else compared_at
    return "" if args.pairs == usual else f"_{args.pairs}"


def json_load(path):
    import json

    return json.loads(path.read_text())


def record_reference():
    """The bundled generator and classifier on the test suite's subset of held-out takes (recorded into
    tests/data/bundled_subset_reference.json, which tests/test_bundled_models.py re-checks)."""
    import json

    import jaxcontact as jc
    from common import ROOT
    from jaxcontact.classifier import evaluate_classifier
    from jaxcontact.evaluation.transfer import evaluate_transfer

    ref_path = ROOT / "tests" / "data" / "bundled_subset_reference.json"
    ref = json.loads(ref_path.read_text())
    sources = D.discover(bandai_folders())
    by_take = {s.take: s for s in sources}
    sub = D.build_dataset(sources=[by_take[t] for t in ref["takes"]])
    model, clf = jc.load_transfer(), jc.load_style_classifier()
    c = evaluate_classifier(clf, sub, "all")
    ref["classifier"] = {k: c[k] for k in ("clip_accuracy", "window_accuracy", "clips", "windows")}
    t = evaluate_transfer(model, clf, sub, split="all", pairs=8, seed=0)
    ref["transfer"] = {"pairs": 8, "split": "all", "seed": 0, "style_1.0": t["style"]["1.0"], "zswap": t["zswap"]}
    write_json(ref_path, ref)
    print(f"recorded the bundled generator and classifier on the subset into {ref_path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("classifier")
    s.add_argument("--run", default="default")
    sub.add_parser("probe")
    s = sub.add_parser("bundle")
    s.add_argument("--run", default="cpu")
    s.add_argument("--classifier", default="default")
    s.add_argument("--manifold", metavar="FILE", help="the manifold file in the package, exported from the run's "
                   "manifold workdir, that the bundled generator names (its evaluation read from eval_test_manifold-<stem>.json)")
    s.add_argument("--drift-gain", type=float, help="the drift gain the generator's file carries, its evaluation "
                   "read from eval_test_k<K>.json (default: the manifold's own)")
    s.add_argument("--trajectory-dial", choices=TRAJECTORY_DIALS, help="the trajectory dial the generator's file "
                   "carries, its evaluation read from eval_test[_k<K>]_tj-path.json for path (default: code)")
    s.add_argument("--contact-dial", choices=CONTACT_DIALS, help="the contact dial the generator's file "
                   "carries (its evaluation's file name ends _ct-gait or _ct-timing; default: code)")
    s = sub.add_parser("recard")
    s.add_argument("--run", default="cpu-residual-then-style")
    s.add_argument("--manifold", metavar="FILE", help="as for bundle")
    s.add_argument("--drift-gain", type=float, help="as for bundle")
    s.add_argument("--trajectory-dial", choices=TRAJECTORY_DIALS,
                   help="the trajectory dial the bundled file carries from now on, its evaluation read from "
                        "eval_test[_k<K>]_tj-path.json for path (default: the file's own)")
    s.add_argument("--contact-dial", choices=CONTACT_DIALS, help="likewise the contact dial (_ct-gait, _ct-timing)")
    s = sub.add_parser("lock-select")
    s.add_argument("--run", default="cpu-residual-then-style")
    s.add_argument("--pairs", type=int, default=64)
    s.add_argument("--seed", type=int, default=0)
    for name in ("eval", "dials", "per-style", "feet", "gait", "root-path", "zswap"):
        s = sub.add_parser(name)
        s.add_argument("--run", default="cpu")
        s.add_argument("--pairs", type=int, default=64 if name == "dials" else 256)
        s.add_argument("--split", choices=("val", "test"), default="test")
        s.add_argument("--seed", type=int, default=0)
        s.add_argument("--drift-gain", type=float, help="reconstruct at this drift gain (default: the manifold's own)")
        s.add_argument("--manifold", metavar="W", help="decode through this manifold (a workdir or a file) instead of "
                       "the one the generator's run names, e.g. the file exported from that run's manifold workdir, "
                       "which carries its drift gain")
        if name in ("eval", "dials", "gait"):
            s.add_argument("--lock-feet", choices=("fdelta", "content", "self", "fdelta|self"),
                           help="lock the outputs' feet by IK on f_δ(H) of the output or on the content's contacts "
                                "(the post-process the paper compares against, its Table 4; not its method)")
        if name == "zswap":
            continue
        s.add_argument("--trajectory-dial", choices=TRAJECTORY_DIALS, default="code",
                       help="what the trajectory weight interpolates: the paper's trajectory code (the default, whatever "
                            "the generator's file carries), or the hip's slow part (a departure, the bundled file's)")
        s.add_argument("--contact-dial", choices=CONTACT_DIALS, default="code",
                       help="what the contact weight interpolates: the paper's contact-timing code (the default), or "
                            "the hip's gait, what its moving average leaves (a departure), or that gait blended in step "
                            "(timing, a departure, the bundled file's)")
        s.add_argument("--style-dial", choices=STYLE_DIALS, default="code",
                       help="what the style weight moves besides the style codes: nothing (code, the paper's, the "
                            "default), or the hip's gait too, re-timed into the output's steps (gait, a departure)")
        s.add_argument("--slow-frames", type=int, help="the path, gait and timing dials' moving average in frames (default 31)")
        if name == "eval":
            s.add_argument("--project", action="store_true",
                           help="project each output onto the manifold once more (a post-process probe, not the paper's)")
    args = ap.parse_args()
    {"classifier": cmd_classifier, "probe": cmd_probe, "eval": cmd_eval, "dials": cmd_dials, "per-style": cmd_per_style,
     "feet": cmd_feet, "gait": cmd_gait, "root-path": cmd_root_path, "bundle": cmd_bundle, "recard": cmd_recard, "lock-select": cmd_lock_select,
     "zswap": cmd_zswap}[args.cmd](args)


if __name__ == "__main__":
    main()
