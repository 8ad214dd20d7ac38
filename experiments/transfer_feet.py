"""The feet and the gait of style-transferred windows (``python experiments/transfer.py feet | gait |
lock-select``): foot skating beside the feet's heights, gait by style in the data and in the outputs, and the
IK foot lock's settings chosen on validation pairs (a post-process the paper compares against)."""

import numpy as np
from common import run_dir, write_json
from transfer_common import dataset, load_models, pairs_suffix, variant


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

    ds = dataset()
    model, clf = load_models(args.run)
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


def cmd_feet(args):
    """Where the feet are, style transfer at 1.0 against the content (the data), on the eval pairs: Fv, the
    heights of the four foot joints, the share of frames with one below Fv's 2.5 cm, and the median height
    of a leg's lowest joint on the content's stance frames. A lower Fv with feet hovering above 2.5 cm is
    not less skating."""
    from jaxcontact.metrics import foot_skating
    from jaxcontact.evaluation.transfer import draw_pairs

    ds = dataset()
    model, clf = load_models(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = variant(args)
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

    ds = dataset()
    model, clf = load_models(args.run, manifold=args.manifold, drift_gain=args.drift_gain, args=args)
    flags, suffix = variant(args)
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
    write_json(run_dir("transfer", args.run) / f"gait_{args.split}{pairs_suffix(args)}{suffix}.json", out)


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
