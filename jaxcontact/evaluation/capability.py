"""The manifold's capability (the paper's Table 5) on whole held-out walks, without a generator: the hip
scaled to 0.5 and 1.5 of its speed, another walk's hip, and projection onto the manifold, of raw clips and of
samples along a test hip.

Every number is read off the animation the manifold's decoder and the reconstruction write (by the model's
:class:`~jaxcontact.InferenceRules`, or the ones given), re-encoded and labelled by the same contact rule as the
data: contact precision/recall (events within the paper's tolerance), the ground path's error against the hip
it should follow, and foot skating (Fv) with the data's own beside it. The paper applies these to its
style-transfer outputs; here they apply to raw walks, so FMD and SA (which need a style to judge) are absent.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..control import decode_along_jit, replace_hip, scale_speed
from ..core import rotations as rot
from ..manifold import decoded_motion, per_joint, project_clip, sample_clip
from ..metrics import contact_precision_recall, event_offsets, foot_skating, trajectory_error
from ..representation.clip import encode_motion
from ..representation.features import integrate_hip

__all__ = ["SPEEDS", "capability_clips", "evaluate_capability"]

SPEEDS = (0.5, 1.5)  # the paper's hip scaling factors


def capability_clips(ds, profile, split: str = "test", content: str = "walk") -> list:
    """The whole clips of ``ds``'s ``split`` whose content is ``content``, read from their files and encoded on
    ``profile`` (the manifold's)."""
    from ..io.bvh import load_bvh

    srcs = [ds.sources[i] for i in ds.clip_ids(split) if ds.sources[i].content == content]
    return [encode_motion(load_bvh(s.path), profile, source=s.path) for s in srcs]


def _written(model, clip, features, hip):
    """The animation D(z, h) reconstructs to, re-encoded (its contact labels and root path)."""
    return encode_motion(decoded_motion(model, clip, features, hip), clip.profile)


def _hip_path(clip, hip):
    """The root path ``hip`` integrates to from the clip's first root position and heading."""
    pos, yaw = integrate_hip(jnp.asarray(hip))
    y0 = float(clip.encoded.root_yaw[0])
    start = rot.from_yaw(jnp.asarray(y0, jnp.float32))
    return np.asarray(clip.encoded.root_pos[0] + rot.rotate(start, pos)), np.asarray(yaw) + y0


def _crop(clip, frames: int):
    mo = clip.motion
    return encode_motion(mo.replace(rotations=mo.rotations[:frames], translations=mo.translations[:frames]), clip.profile)


def _distance(root_pos) -> float:
    """Ground distance travelled (cm) along a root path ``(F, 3)``."""
    return float(np.sum(np.linalg.norm(np.diff(np.asarray(root_pos)[:, [0, 2]], axis=0), axis=-1)))


def _feet(clip):
    return clip.positions[:, list(clip.joint_index().feet)] - np.array([0.0, float(clip.encoded.floor), 0.0])


def evaluate_capability(model, clips, *, rules=None, seed: int = 0, progress=None) -> dict:
    """Table 5's rows for the manifold ``model`` on ``clips`` (whole encoded walks, e.g. from
    :func:`capability_clips`), reconstructed by ``rules`` (None: the model's own). ``progress(row)`` before each
    row. Returns ``{"rows": {name: metrics}, "rules": the rules' fields}``: the rows ``projection of raw clips``,
    ``data`` (Fv only), ``hip scaling 0.5`` / ``1.5`` (also stance shares, event offsets and the distance
    travelled against the unscaled projection's), ``hip replacing`` (each clip along the next one's hip, both cut
    to the shorter), ``samples along a test hip`` (z ~ N(0, I), seeded by ``seed`` and the clip's index) and
    ``projection of the samples``."""
    if len(clips) < 2:
        raise ValueError(f"the capability rows need at least 2 clips (hip replacing takes the next clip's hip), got {len(clips)}")
    m = model if rules is None else model.with_rules(rules)
    say = progress or (lambda row: None)
    rows = {}

    def add(name, refs, outs, paths, note):
        c = contact_precision_recall([o.contacts for o in outs], [r.contacts for r in refs])
        xz = [trajectory_error(o.encoded.root_pos, o.encoded.root_yaw, p, y) for o, (p, y) in zip(outs, paths)]
        rows[name] = {"xz_cm": float(np.mean([x[0] for x in xz])), "angle_rad": float(np.mean([x[1] for x in xz])),
                      "contact_precision": c.precision, "contact_recall": c.recall,
                      "foot_skating": float(np.mean([foot_skating(_feet(o)) for o in outs])), "note": note}

    own = [(c.encoded.root_pos, c.encoded.root_yaw) for c in clips]
    say("projection of raw clips")
    proj = [_written(m, c, project_clip(m, c.features, c.hip), c.hip) for c in clips]
    add("projection of raw clips", clips, proj, own, "z = E(M) (posterior mean), D(z, h); against the clip itself")
    rows["data"] = {"foot_skating": float(np.mean([foot_skating(_feet(c)) for c in clips]))}
    for s in SPEEDS:
        name = f"hip scaling {s:g}"
        say(name)
        outs, paths, ratio = [], [], []
        for c, p in zip(clips, proj):
            h = np.asarray(scale_speed(c.hip, s))
            w = _written(m, c, decode_along_jit(m, c.features, c.hip, h), h)
            outs.append(w)
            paths.append(_hip_path(c, h))
            ratio.append(_distance(w.encoded.root_pos) / _distance(p.encoded.root_pos))
        add(name, proj, outs, paths,
            "D(z, s·(v_x, v_z), ω_y); contacts against the unscaled projection, path against the scaled hip's")
        r = rows[name]
        within2 = contact_precision_recall([o.contacts for o in outs], [p.contacts for p in proj], tolerance=2)
        r["contact_precision_within_2_frames"], r["contact_recall_within_2_frames"] = within2.precision, within2.recall
        off = [event_offsets(o.contacts, q.contacts) for o, q in zip(outs, proj)]
        for kind in ("touch_down", "lift_off"):  # the stance's ends: where the events move, and by how much
            o = np.concatenate([x[kind] for x in off])
            r[f"{kind}_offset_frames_mean"] = float(o.mean()) if o.size else None
            r[f"{kind}_offset_within_1_frame"] = float(np.mean(np.abs(o) <= 1)) if o.size else None
        r["events_unmatched_within_5_frames"] = int(sum(x["unmatched"] for x in off))
        r["stance_share"] = float(np.mean([o.contacts.mean() for o in outs]))
        r["stance_share_unscaled"] = float(np.mean([p.contacts.mean() for p in proj]))
        r["distance_ratio"] = float(np.mean(ratio))
        r["distance_ratio_min_max"] = [float(np.min(ratio)), float(np.max(ratio))]
    say("hip replacing")
    outs, donors, paths = [], [], []
    for k, c in enumerate(clips):
        d = clips[(k + 1) % len(clips)]
        n = min(c.num_frames, d.num_frames)
        c, d = _crop(c, n), _crop(d, n)
        h = np.asarray(replace_hip(c.hip, d.hip))
        outs.append(_written(m, c, decode_along_jit(m, c.features, c.hip, h), h))
        donors.append(d)
        paths.append(_hip_path(c, h))  # the donor's hip integrated from the clip's start, where the output starts
    add("hip replacing", donors, outs, paths, "D(z of the clip, h of the next test walk), both cut to the shorter; "
        "contacts against the donor's, path against the donor's hip integrated from the clip's start")
    say("samples along a test hip")
    samples = [_written(m, c, np.asarray(sample_clip(m, c.hip, 1, jax.random.PRNGKey(seed + k))[0]), c.hip)
               for k, c in enumerate(clips)]
    add("samples along a test hip", clips, samples, own, "z ~ N(0, I), D(z, h); against the clip that gave h")
    say("projection of the samples")
    proj_s = [_written(m, c, project_clip(m, per_joint(m, s_.features), s_.hip), s_.hip) for c, s_ in zip(clips, samples)]
    add("projection of the samples", clips, proj_s, own, "the samples above projected again")
    return {"rows": rows, "rules": m.rules.to_dict()}
