"""Evaluating style transfer: the paper's three experiments (style, contact, trajectory) at factors 0.5
and 1.0 (spec §5.7), and the z-swap baseline, on pairs of held-out windows.

Pairs: a content window and a style window (the manifold's length, about 2 s) from clips of different
style labels, at seeded random offsets. Every metric is computed on the reconstructed animation
(velocity-based, by the generator's :class:`~jaxcontact.InferenceRules`):

* ``xz_cm``, ``angle_rad``: the ground path of the output against the reference trajectory (the content's,
  or in the trajectory experiment at 1.0 the trajectory motion's), both from the same start, averaged
  over the window's frames (at 0.5 the trajectory experiment has no reference: null, as in the paper). The
  path is the one the output's hip signal integrates to, along which the animation's root frame is
  placed; velocity-based reconstruction lets the animated hip joint leave it a little, which
  ``experiments/transfer.py root-path`` measures;
* ``sa``: top-1 accuracy of the style classifier against the style motion's label; ``style_probability``:
  the classifier's mean probability of that label. The classifier sees the animation re-encoded as the
  data are (:func:`jaxcontact.manifold.model.animation_features`), not the decoded features, which the
  velocity-based animation does not follow exactly;
* ``fmd``: the Fréchet distance of the classifier's embeddings, outputs against real held-out windows of
  the same target labels (one real window per pair, from another clip of the target style when there is
  one), both reconstructed and re-encoded the same way;
* ``contact_precision``, ``contact_recall``: contact events of the animation against the clip whose
  contact timing was asked for (the content's; in the contact experiment at 1.0 the style motion's; at
  0.5 there is no such clip and, as the paper's starred numbers, f_δ(H) of the output is the reference);
* ``foot_skating``: Fv of the output; ``foot_skating_data``: Fv of the content windows reconstructed the
  same way.

The experiments' weights (ASSUMED from the paper's text, spec §5.7): style f → (style f, contact 0,
trajectory 0); contact f → (style 1, contact f from the style motion, trajectory 0); trajectory f →
(style 1, contact 0, trajectory f from the style motion).

``lock`` (:data:`LOCKS`, off by default): the outputs' feet locked by IK after reconstruction
(:mod:`jaxcontact.representation.footlock`, its default half-life and leash unless ``(source, half_life,
radius_cm)`` is given), on f_δ(H) of the output, on the content's contact labels, on the unlocked animation's
own labels (``self``) or on either of f_δ(H) and those (``fdelta|self``):
the post-process the paper compares its method against (its Table 4), not its method. The content windows
that ``foot_skating_data`` and FMD's real windows come from, and the z-swap, are not locked.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..classifier.model import StyleClassifier
from ..classifier.model import embedding as clf_embedding
from ..classifier.model import logits as clf_logits
from ..classifier.train import labelled_clips
from ..datasets import WindowDataset
from ..fdelta import model as fdm
from ..manifold import model as mm
from ..metrics import contact_precision_recall, foot_skating, frechet_distance, trajectory_error
from ..representation.contacts import foot_contacts
from ..representation.features import integrate_hip
from ..transfer.api import transfer
from ..transfer.model import TransferModel

__all__ = ["EXPERIMENTS", "DIAL_GRID", "LOCKS", "dial_quantities", "dial_sweep", "draw_pairs", "run_pairs", "run_windows",
           "evaluate_transfer", "experiment_weights", "score"]

EXPERIMENTS = ("style", "contact", "trajectory")
METRICS = ("xz_cm", "angle_rad", "fmd", "sa", "style_probability", "contact_precision", "contact_recall",
           "foot_skating", "foot_skating_data")


# no foot locking; locked on the output's f_δ(H); on the content's contacts; on the unlocked animation's own
# contact labels (as a clean-up of any motion would); on either of the first and the last
LOCKS = (None, "fdelta", "content", "self", "fdelta|self")


def _lock_setting(lock):
    """``lock`` as ``(source, half_life, radius_cm)`` or None: a :data:`LOCKS` name takes the footlock
    module's defaults; a tuple names all three."""
    from ..representation.footlock import HALF_LIFE, RADIUS_CM

    source, rest = (lock[0], tuple(lock[1:])) if isinstance(lock, tuple) else (lock, (HALF_LIFE, RADIUS_CM))
    if source not in LOCKS or len(rest) != 2 or (source is None and isinstance(lock, tuple)):
        raise ValueError(f"lock must be one of {LOCKS} or (source, half_life, radius_cm), got {lock!r}")
    return None if source is None else (source, float(rest[0]), None if rest[1] is None else float(rest[1]))


def experiment_weights(experiment: str, factor: float) -> tuple[float, float, float]:
    """(style, contact, trajectory) weights of one experiment at one factor."""
    if experiment == "style":
        return factor, 0.0, 0.0
    if experiment == "contact":
        return 1.0, factor, 0.0
    if experiment == "trajectory":
        return 1.0, 0.0, factor
    raise ValueError(f"experiment must be one of {EXPERIMENTS}, got {experiment!r}")


def draw_pairs(ds: WindowDataset, split: str, n: int, seed: int = 0, styles_from: str | None = "dataset-2",
               labels=None, validation_fraction: float = 0.1, validation_seed: int = 1) -> dict:
    """``n`` (content, style) window pairs from clips of ``split`` with different style labels, and one
    real window of each pair's target style (from another clip of that style when there is one).
    Returns starts ``(n, 2)`` for ``content``, ``style``, ``real``, label indices and the labels."""
    if split == "val":
        ds = ds.with_validation(validation_fraction, validation_seed)
    clips, y, labels = labelled_clips(ds, split, styles_from, labels)
    T = ds.config.window
    lengths = np.asarray([ds.clip_start[c + 1] - ds.clip_start[c] for c in clips])
    ok = lengths >= T
    clips, y, lengths = clips[ok], y[ok], lengths[ok]
    if len(set(y.tolist())) < 2:
        raise ValueError(f"pairs need held-out clips of at least two style labels in split {split!r}")
    rng = np.random.default_rng(seed)
    out = {"content": [], "style": [], "real": [], "content_label": [], "style_label": []}
    for _ in range(n):
        i = rng.integers(len(clips))
        others = np.nonzero(y != y[i])[0]
        j = others[rng.integers(len(others))]
        same = np.nonzero((y == y[j]) & (np.arange(len(clips)) != j))[0]
        r = same[rng.integers(len(same))] if len(same) else j
        for key, k in (("content", i), ("style", j), ("real", r)):
            out[key].append((clips[k], rng.integers(lengths[k] - T + 1)))
        out["content_label"].append(y[i])
        out["style_label"].append(y[j])
    res = {k: np.asarray(v, np.int64) for k, v in out.items()}
    res["labels"] = labels
    return res


# Two programs per batch rather than one: the outputs, then what is judged of them. The plain, projected,
# z-swap and foot-locked evaluations share the first or the second instead of compiling all of both again.
@partial(jax.jit, static_argnames=("zswap", "project"))
def _outputs(model: TransferModel, cf, ch, sf, sh, ws, wc, wt, *, zswap=False, project=False):
    m = model.manifold
    if zswap:  # E(M_s) decoded with h_c, no generator
        mu, _ = mm.encode(m, sf, sh)
        feats = mm.per_joint(m, mm.decode(m, mu, ch))
        hip = ch
    else:
        out = jax.vmap(lambda a, b, c, d: transfer(model, (a, b), (c, d), style_weight=ws, contact_weight=wc,
                                                   trajectory_weight=wt))(cf, ch, sf, sh)
        feats, hip = out.features, out.hip
    if project:  # the output once more through the manifold: E along its own hip, μ decoded along it
        feats = mm.per_joint(m, mm.project(m, feats, hip))
    return feats, hip


@partial(jax.jit, static_argnames=("feet", "eps_v", "eps_h", "lock"))
def _judged(model: TransferModel, clf: StyleClassifier, feats, hip, cf, ch, cc, *, feet, eps_v, eps_h, lock=None):
    m = model.manifold
    if lock is None:
        gp, anim = mm.animate_and_encode(m, feats, hip)  # the classifier judges the animation, as saved
    else:
        source, half_life, radius = lock
        own = lambda g: foot_contacts(g, feet, eps_v, eps_h)  # noqa: E731  (the unlocked animation's labels)
        if source == "content":
            held = cc
        elif source == "self":
            held = own
        else:
            predicted = fdm.predict(model.fdelta, hip)
            held = predicted if source == "fdelta" else lambda g: predicted | own(g)
        gp, anim = mm.animate_and_encode(m, feats, hip, lock_contacts=held, half_life=half_life, radius=radius)
    real_gp = mm.animate(m, cf, ch)
    return {"positions": gp, "contacts": foot_contacts(gp, feet, eps_v, eps_h), "hip": hip,
            "logits": clf_logits(clf, anim), "embedding": clf_embedding(clf, anim),
            "fdelta": fdm.predict(model.fdelta, hip), "real_positions": real_gp, "features": feats}


def _batch(model: TransferModel, clf: StyleClassifier, cf, ch, cc, sf, sh, ws, wc, wt, *, feet, eps_v, eps_h, zswap=False,
           project=False, lock=None):
    feats, hip = _outputs(model, cf, ch, sf, sh, ws, wc, wt, zswap=zswap, project=project)
    return _judged(model, clf, feats, hip, cf, ch, cc, feet=feet, eps_v=eps_v, eps_h=eps_h, lock=lock)


@jax.jit
def _real_embedding(model: TransferModel, clf: StyleClassifier, features, hip):
    """The classifier's embeddings of real windows, reconstructed and re-encoded as the outputs are."""
    return clf_embedding(clf, mm.animation_features(model.manifold, features, hip))


def run_pairs(model: TransferModel, clf: StyleClassifier, ds: WindowDataset, pairs: dict, weights, *, batch: int = 32,
              zswap: bool = False, project: bool = False, lock: str | tuple | None = None) -> list[dict]:
    """The outputs (numpy) of every pair at ``weights`` = (style, contact, trajectory), in batches of a
    fixed size (one compiled program). ``project``: each output put through the manifold once more (the
    encoder's μ of it along its own hip, decoded along that hip), a post-process probe, not the paper's;
    ``lock``: the feet locked after reconstruction (:data:`LOCKS`, module docstring)."""
    res = []
    for k in range(0, len(pairs["content"]), batch):
        sel = pairs["content"][k : k + batch], pairs["style"][k : k + batch]
        res += run_windows(model, clf, *(ds.gather(x) for x in sel), weights, batch=batch, zswap=zswap,
                           eps=(ds.config.eps_v, ds.config.eps_h), project=project, lock=lock)
    return res


def run_windows(model: TransferModel, clf: StyleClassifier, content: dict, style: dict, weights, *, batch: int = 32,
                zswap: bool = False, eps=None, project: bool = False, lock: str | tuple | None = None) -> list[dict]:
    """:func:`run_pairs` on windows given as arrays: ``content`` and ``style`` hold ``features`` (N, T, J,
    12), ``hip`` (N, T, 3) and ``contacts`` (N, T, 2) of N pairs, with the manifold's window length T;
    ``eps``: the contact labels' (velocity, height) thresholds, by default the datasets'."""
    from ..datasets import DatasetConfig

    eps_v, eps_h = eps if eps is not None else (DatasetConfig().eps_v, DatasetConfig().eps_h)
    lock = _lock_setting(lock)
    n = len(content["hip"])
    if len(style["hip"]) != n:
        raise ValueError(f"{n} content windows but {len(style['hip'])} style windows")
    if np.shape(content["hip"])[1:] != (model.window, 3) or np.shape(style["hip"])[1:] != (model.window, 3):
        raise ValueError(f"windows must have the manifold's {model.window} frames: content {np.shape(content['hip'])}, "
                         f"style {np.shape(style['hip'])}")
    feet = model.manifold.feet()
    res = []
    ws, wc, wt = (jnp.float32(w) for w in weights)
    for k in range(0, n, batch):
        idx = np.arange(k, min(k + batch, n))
        pad = np.concatenate([idx, np.repeat(idx[-1:], batch - len(idx))])
        c = {key: np.asarray(v)[pad] for key, v in content.items()}
        s = {key: np.asarray(v)[pad] for key, v in style.items()}
        out = _batch(model, clf, jnp.asarray(c["features"]), jnp.asarray(c["hip"]), jnp.asarray(c["contacts"], bool),
                     jnp.asarray(s["features"]), jnp.asarray(s["hip"]), ws, wc, wt, feet=feet, eps_v=eps_v, eps_h=eps_h,
                     zswap=zswap, project=project, lock=lock)
        out = {key: np.asarray(v)[: len(idx)] for key, v in out.items()}
        for i in range(len(idx)):
            res.append({key: v[i] for key, v in out.items()} | {"content_contacts": c["contacts"][i].astype(bool),
                                                                "style_contacts": s["contacts"][i].astype(bool),
                                                                "content_hip": c["hip"][i], "style_hip": s["hip"][i],
                                                                "content_features": c["features"][i]})
    return res


DIAL_GRID = (0.0, 0.25, 0.5, 0.75, 1.0)


def dial_quantities(outputs: list[dict], style_label, labels=None) -> dict:
    """What each dial moves, over ``outputs`` of :func:`run_windows` whose other motion (style, contact and
    trajectory alike) is the style window: ``style_probability`` (the classifier's probability of
    ``style_label``, one per output), ``contact_f1_vs_contact_motion`` (pooled contact-event F1 against
    the other motion), ``path_cm_to_trajectory_motion`` (mean ground distance of the integrated hips, same
    start); and the content's own: ``path_cm_to_content``, ``contact_precision_vs_content``,
    ``contact_recall_vs_content``, ``mean_joint_distance_to_content_cm``. The contacts are read off each
    output's animation, as the data's are; ``hip_contact_f1_vs_contact_motion`` and ``hip_contact_f1_vs_content``
    score f_δ(H) instead, the contacts of the output's hip signal (what the contact dial moves and the
    manifold decodes the legs along), and ``contact_f1_vs_hip`` the animation's contacts against f_δ(H).
    With ``labels`` (the classifier's)
    also ``style_probability_by_label``, the style probability's mean over the pairs of each other motion's
    label."""
    tgt = np.asarray(style_label)[: len(outputs)]
    p = _softmax(np.stack([o["logits"] for o in outputs]))
    cs = contact_precision_recall([o["contacts"] for o in outputs], [o["style_contacts"] for o in outputs])
    cc = contact_precision_recall([o["contacts"] for o in outputs], [o["content_contacts"] for o in outputs])
    hip = [np.asarray(o["fdelta"], bool) for o in outputs]
    hs, hc = (contact_precision_recall(hip, [o[k] for o in outputs]) for k in ("style_contacts", "content_contacts"))
    ah = contact_precision_recall([o["contacts"] for o in outputs], hip)
    dist = lambda a, b: trajectory_error(*_path(a), *_path(b))[0]  # noqa: E731
    return {"style_probability": float(p[np.arange(len(tgt)), tgt].mean()),
            "contact_f1_vs_contact_motion": cs.f1,
            "hip_contact_f1_vs_contact_motion": hs.f1, "hip_contact_f1_vs_content": hc.f1,
            "contact_f1_vs_hip": ah.f1,
            "path_cm_to_trajectory_motion": float(np.mean([dist(o["hip"], o["style_hip"]) for o in outputs])),
            "path_cm_to_content": float(np.mean([dist(o["hip"], o["content_hip"]) for o in outputs])),
            "contact_precision_vs_content": cc.precision, "contact_recall_vs_content": cc.recall,
            "mean_joint_distance_to_content_cm": float(np.mean([np.linalg.norm(o["positions"] - o["real_positions"], axis=-1).mean()
                                                                for o in outputs]))} | ({} if labels is None else {
            "style_probability_by_label": {labels[k]: float(p[tgt == k, k].mean()) for k in np.unique(tgt)}})


def dial_sweep(model: TransferModel, clf: StyleClassifier, content: dict, style: dict, style_label, *,
               grid=DIAL_GRID, batch: int = 32, eps=None, lock: str | tuple | None = None) -> dict:
    """Each dial over ``grid`` with the other two at 0, the style window being the other motion of all three:
    ``{"style": [{"weight": w, **dial_quantities}, ...], "contact": ..., "trajectory": ...}`` (``lock``: see
    :func:`run_windows`)."""
    out, done = {}, {}
    for dial, i in (("style", 0), ("contact", 1), ("trajectory", 2)):
        rows = []
        for w in grid:
            weights = [0.0, 0.0, 0.0]
            weights[i] = float(w)
            if tuple(weights) not in done:  # the all-zero point is shared by the three dials
                res = run_windows(model, clf, content, style, tuple(weights), batch=batch, eps=eps, lock=lock)
                done[tuple(weights)] = dial_quantities(res, style_label, clf.labels)
            rows.append({"weight": float(w), **done[tuple(weights)]})
        out[dial] = rows
    return out


def _softmax(logits):
    p = np.exp(logits - logits.max(-1, keepdims=True))
    return p / p.sum(-1, keepdims=True)


def _path(hip):
    pos, yaw = integrate_hip(np.asarray(hip, np.float32))
    return np.asarray(pos), np.asarray(yaw)


def score(outputs: list[dict], pairs: dict, real_embeddings: np.ndarray, *, contact_ref: str = "content",
          path_ref: str | None = "content") -> dict:
    """The metrics (module docstring) of a list of outputs; ``contact_ref``: ``content``, ``style`` or
    ``fdelta`` (the output's own f_δ(H), the paper's starred numbers); ``path_ref``: ``content``,
    ``style`` or None."""
    res = {}
    if path_ref is not None:
        xz, ang = np.mean([trajectory_error(*_path(o["hip"]), *_path(o[f"{path_ref}_hip"])) for o in outputs], axis=0)
        res["xz_cm"], res["angle_rad"] = float(xz), float(ang)
    else:
        res["xz_cm"] = res["angle_rad"] = None
    target = np.asarray(pairs["style_label"][: len(outputs)])
    logits = np.stack([o["logits"] for o in outputs])
    prob = _softmax(logits)
    res["sa"] = float(np.mean(np.argmax(logits, -1) == target))
    res["style_probability"] = float(np.mean(prob[np.arange(len(target)), target]))
    res["fmd"] = frechet_distance(np.stack([o["embedding"] for o in outputs]), real_embeddings[: len(outputs)])
    ref_key = {"content": "content_contacts", "style": "style_contacts", "fdelta": "fdelta"}[contact_ref]
    cc = contact_precision_recall([o["contacts"] for o in outputs], [np.asarray(o[ref_key], bool) for o in outputs])
    res["contact_precision"], res["contact_recall"] = cc.precision, cc.recall
    return res


def pair_skating(outputs, feet) -> tuple[np.ndarray, np.ndarray]:
    """Fv of each output of :func:`run_pairs` / :func:`run_windows` and of its content window reconstructed
    the same way, over the ``feet`` joints: two arrays of one value per pair."""
    fv = np.array([foot_skating(o["positions"][:, list(feet)]) for o in outputs])
    fd = np.array([foot_skating(o["real_positions"][:, list(feet)]) for o in outputs])
    return fv, fd


def _skating(outputs, feet):
    fv, fd = pair_skating(outputs, feet)
    return float(np.mean(fv)), float(np.mean(fd))


def evaluate_transfer(model: TransferModel, clf: StyleClassifier, ds: WindowDataset, split: str = "test",
                      pairs: int = 256, seed: int = 0, factors=(0.5, 1.0), batch: int = 32,
                      experiments=EXPERIMENTS, project: bool = False, lock: str | tuple | None = None) -> dict:
    """The three experiments (or those named in ``experiments``) at each factor and the z-swap baseline (module
    docstring), JSON-ready. ``batch``: pairs per compiled call (the numbers do not depend on it).
    ``project``: the experiments' outputs projected once more (:func:`run_pairs`; the z-swap as it is);
    ``lock``: their feet locked (module docstring)."""
    unknown = [e for e in experiments if e not in EXPERIMENTS]
    if unknown:
        raise ValueError(f"unknown experiments {unknown}; they are {EXPERIMENTS}")
    P = draw_pairs(ds, split, pairs, seed, labels=clf.labels)
    real = ds.gather(P["real"])
    real_emb = np.concatenate([np.asarray(_real_embedding(model, clf, real["features"][k : k + batch], real["hip"][k : k + batch]))
                               for k in range(0, len(real["hip"]), batch)])
    feet = model.manifold.feet()
    out = {"pairs": int(pairs), "split": split, "seed": seed, **model.rules.to_dict(), "window": int(model.window),
           "labels": list(P["labels"]),
           **({"outputs_projected": True} if project else {}),
           **({"feet_locked": dict(zip(("on", "half_life", "radius_cm"), _lock_setting(lock)))} if lock else {})}
    for exp in experiments:
        out[exp] = {}
        for f in factors:
            res = run_pairs(model, clf, ds, P, experiment_weights(exp, f), batch=batch, project=project, lock=lock)
            contact_ref = "style" if (exp == "contact" and f == 1.0) else ("fdelta" if exp == "contact" else "content")
            path_ref = "style" if (exp == "trajectory" and f == 1.0) else (None if exp == "trajectory" else "content")
            sc = score(res, P, real_emb, contact_ref=contact_ref, path_ref=path_ref)
            sc["foot_skating"], sc["foot_skating_data"] = _skating(res, feet)
            sc["contact_reference"], sc["path_reference"] = contact_ref, path_ref
            if exp == "contact":
                c2 = contact_precision_recall([o["contacts"] for o in res], [o["content_contacts"] for o in res])
                sc["contact_precision_vs_content"], sc["contact_recall_vs_content"] = c2.precision, c2.recall
            if exp == "trajectory" and f == 1.0:
                sc["xz_cm_vs_content"] = score(res, P, real_emb, path_ref="content")["xz_cm"]
            out[exp][f"{f:.1f}"] = sc
    res = run_pairs(model, clf, ds, P, (1.0, 0.0, 0.0), batch=batch, zswap=True)
    sc = score(res, P, real_emb)
    sc["foot_skating"], sc["foot_skating_data"] = _skating(res, feet)
    out["zswap"] = sc
    return out
