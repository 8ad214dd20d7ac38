"""The generator's evaluation (``python experiments/transfer.py eval | zswap | dials | per-style |
root-path``): the paper's SA, FMD, contacts and trajectory error per dial on window pairs, the z-swap alone,
each dial swept from 0 to 1, SA by style, and the ground path read three ways."""

import time

import numpy as np
from common import run_dir, write_json
from transfer_common import dataset, load_models, pairs_suffix, variant


def cmd_eval(args):
    from jaxcontact.evaluation.transfer import evaluate_transfer

    model, clf = load_models(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    ds = dataset(model.window)
    flags, suffix = variant(args)
    t0 = time.time()
    res = evaluate_transfer(model, clf, ds, split=args.split, pairs=args.pairs, seed=args.seed, project=args.project,
                            lock=args.lock_feet)
    res["seconds"] = round(time.time() - t0, 1)
    res["command"] = f"python experiments/transfer.py eval --run {args.run} --pairs {args.pairs} --split {args.split}" + flags
    res["step"] = model.info.get("step")
    name = f"eval_{args.split}{pairs_suffix(args)}{suffix}"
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

    ds = dataset()
    model, clf = load_models(args.run, manifold=args.manifold, drift_gain=args.drift_gain)
    flags, suffix = variant(args)
    t0 = time.time()
    res = evaluate_transfer(model, clf, ds, split=args.split, pairs=args.pairs, seed=args.seed, experiments=())
    out = {"command": f"python experiments/transfer.py zswap --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "manifold": args.manifold or f"the one {args.run} was trained with",
           **{k: res[k] for k in ("pairs", "split", "seed", "mode", "drift_gain", "window", "labels")},
           "zswap": res["zswap"], "seconds": round(time.time() - t0, 1)}
    print("zswap: " + "  ".join(f"{k} {v:.3f}" for k, v in res["zswap"].items() if isinstance(v, float)))
    write_json(run_dir("transfer", "zswap") / f"zswap_{args.split}{pairs_suffix(args)}{suffix}.json", out)


def cmd_dials(args):
    """Each dial from 0 to 1 in steps of 0.25 with the other two at 0: its own quantity and the other two."""
    from jaxcontact.evaluation.transfer import dial_sweep, draw_pairs

    ds = dataset()
    model, clf = load_models(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = variant(args)
    P = draw_pairs(ds, args.split, args.pairs, args.seed, labels=clf.labels)
    out = {"command": f"python experiments/transfer.py dials --run {args.run} --pairs {args.pairs} --split {args.split}" + flags,
           "pairs": args.pairs, "split": args.split, "note": "the contact and trajectory motion is the style motion"}
    out |= dial_sweep(model, clf, ds.gather(P["content"]), ds.gather(P["style"]), P["style_label"],
                      eps=(ds.config.eps_v, ds.config.eps_h), lock=args.lock_feet)
    for dial in ("style", "contact", "trajectory"):
        for q in out[dial]:
            print(f"{dial:10s} {q['weight']:.2f}: " + "  ".join(f"{k} {v:.3f}" for k, v in q.items() if isinstance(v, float) and k != "weight"))
    write_json(run_dir("transfer", args.run) / f"dials_{args.split}{pairs_suffix(args, 64)}{suffix}.json", out)


def cmd_per_style(args):
    """SA of style transfer at 1.0 and of the z-swap, by the style motion's label, on the eval pairs, with
    each label's foot skating (Fv of the outputs, and of the content windows reconstructed as the data's)."""
    from jaxcontact.evaluation.transfer import draw_pairs, pair_skating, run_windows

    ds = dataset()
    model, clf = load_models(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = variant(args)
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
    write_json(run_dir("transfer", args.run) / f"per_style_{args.split}{pairs_suffix(args)}{suffix}.json", out)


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

    ds = dataset()
    model, clf = load_models(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = variant(args)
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
    write_json(run_dir("transfer", args.run) / f"root_path_{args.split}{pairs_suffix(args)}{suffix}.json", out)
