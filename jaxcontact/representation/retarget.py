"""Retargeting a motion onto the model's skeleton and the model's output back onto the user's own rig.

**Onto the model** (position space, through each skeleton's rest pose as the shared reference): every
model joint whose canonical joint (:mod:`jaxcontact.core.skeleton_map`) the file has takes the direction of
the file's bone from that joint to its canonical child (so joints in between, such as CMU's ``LHipJoint``
or 100STYLE's ``Chest2``, bend the chain as they do in the file), with its twist from the file joint's own
rotation carried onto a reference axis of the body (forward for the spine, arms and legs; the side axis for
feet and toes; both axes from each rest pose: up from the root to the head, left from the right thigh to
the left). The root takes its frame from the thighs and the spine; joints without a canonical child (head,
hands, toes) take the file joint's rotation relative to the two rest poses. The hip path is scaled by the
ratio of the legs (the model's over the file's) so that hip speed per leg length, and with it the contact
timing, stays the file's. A Bandai-Namco file onto the Bandai-Namco model gives its own motion back
(to float rounding).

**Back onto the file's rig** the model's change is carried over joint by joint: each canonical joint's
global rotation gets the world-space change the model made to its counterpart (output against the
retargeted input), ``G_out = G_model_out · G_model_in⁻¹ · G_file``; every other joint (fingers, extra spine
joints, props) keeps its local rotation from the file, so it follows its canonical ancestor; the root's
path gets the model's change divided by the leg ratio. Bone directions of the output are then exactly the
model output's, the rig keeps its joint order, offsets, channels, rotation orders, end sites and rest pose,
and the change is interpolated (slerp) to the file's own frame rate.

Both directions are pure ``jax.numpy`` functions of arrays (:func:`onto_model_rotations`,
:func:`back_rotations`): they ``jit``, ``vmap`` over clips and differentiate.
"""

from __future__ import annotations

import dataclasses
import jax
import jax.numpy as jnp
import numpy as np

from ..core import rotations as rot
from ..core.motion import Motion, default_channels
from ..core.pytree import bundle
from ..core.skeleton import Skeleton
from ..core.skeleton_map import SkeletonMatch, match_skeleton
from .prepare import FPS, onto_skeleton, prepare, resample

__all__ = ["RetargetPlan", "Retargeting", "plan_retarget", "onto_model_rotations", "back_rotations", "retarget"]

# the canonical child whose direction each canonical joint follows (root, head, hands and toes: none)
CHILD = {"spine": ("chest", "neck", "head"), "chest": ("neck", "head"), "neck": ("head",),
         **{f"{a}_{s}": (f"{b}_{s}",) for s in "lr" for a, b in
            (("clavicle", "upper_arm"), ("upper_arm", "forearm"), ("forearm", "hand"),
             ("thigh", "shin"), ("shin", "foot"), ("foot", "toe"))}}
# a leaf's own bone: from its canonical parent
LEAF_PARENT = {"head": ("neck", "chest"), "hand_l": ("forearm_l",), "hand_r": ("forearm_r",),
               "toe_l": ("foot_l",), "toe_r": ("foot_r",)}
SIDE_AXIS = {"foot_l", "foot_r", "toe_l", "toe_r"}  # twist referenced to the body's side axis, not forward

KIND_ROOT, KIND_BONE, KIND_LEAF, KIND_REST = 0, 1, 2, 3


@bundle("axis", "model_frame", "leaf", "ratio")
@dataclasses.dataclass(frozen=True)
class RetargetPlan:
    """One file skeleton onto one model skeleton: index tuples (static: they decide the program) and the
    rest-pose frames and leg ratio (arrays: traced, so a plan of another file with the same joints reuses
    the compiled program).

    Attributes:
        kind: per model joint: root, bone, leaf or rest (no counterpart in the file: the model's rest pose).
        src: the file joint of each model joint (0 where none); child: the file joint its direction points to.
        root_joints: file joints left thigh, right thigh, root and spine (for the root's frame).
        model_parents: the model skeleton's parents.
        ancestor: per file joint, the model joint of its nearest canonical ancestor-or-self.
        axis: ``(Jm, 3)`` the file's reference axis (world, rest pose) for each joint's twist.
        model_frame: ``(Jm, 3, 3)`` each model joint's rest frame (bone direction, reference axis).
        leaf: ``(Jm, 3, 3)`` file rest frame · model rest frameᵀ, for joints without a canonical child.
        ratio: the model's leg over the file's (both cm).
    """

    kind: tuple
    src: tuple
    child: tuple
    root_joints: tuple
    model_parents: tuple
    ancestor: tuple
    axis: np.ndarray
    model_frame: np.ndarray
    leaf: np.ndarray
    ratio: np.ndarray


def _frame(x, y, xp=jnp):
    """Rotation matrices whose columns are x̂, the part of y orthogonal to x̂, and their cross product."""
    e1 = x / xp.sqrt(xp.maximum(xp.sum(x * x, -1, keepdims=True), 1e-24))
    y = y - xp.sum(y * e1, -1, keepdims=True) * e1
    e2 = y / xp.sqrt(xp.maximum(xp.sum(y * y, -1, keepdims=True), 1e-24))
    return xp.stack([e1, e2, xp.cross(e1, e2)], axis=-1)


def _body_axes(p: np.ndarray, m: dict[str, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, left, up) unit axes of a pose from its root, head and thighs."""
    up = p[m["head"]] - p[m["root"]]
    up /= np.linalg.norm(up)
    left = p[m["thigh_l"]] - p[m["thigh_r"]]
    left = left - np.dot(left, up) * up
    left /= np.linalg.norm(left)
    return np.cross(left, up), left, up


def _first(m: dict[str, int], names, p=None, frm=None) -> int | None:
    """The first of ``names`` that ``m`` maps (with ``p`` and ``frm``: the first not at ``frm``'s position;
    CMU skeletons put LowerBack on the root and Neck on Spine1, bones of length zero)."""
    for n in names:
        if n in m and (p is None or np.linalg.norm(p[m[n]] - p[frm]) > 1e-6 * max(1.0, float(np.abs(p).max()))):
            return m[n]
    return None


def _shortest_arc(u, v):
    """The rotation matrix of the shortest arc taking direction ``u`` to ``v``."""
    u, v = u / np.linalg.norm(u), v / np.linalg.norm(v)
    c, w = float(np.dot(u, v)), np.cross(u, v)
    if c < -1 + 1e-9:  # opposite: half a turn about any axis orthogonal to u
        a = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
        a /= np.linalg.norm(a)
        return 2 * np.outer(a, a) - np.eye(3)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def _matrix(q):
    return np.asarray(rot.to_matrix(np.asarray(q, np.float32)), np.float64)


def reference_pose(skeleton: Skeleton, m: dict[str, int], start=None):
    """A T-pose of ``skeleton`` (global rotation matrices ``(J, 3, 3)`` and positions ``(J, 3)``): from the
    ``start`` pose (local rotations ``(J, 4)``; default the rest pose), each canonical bone in turn from the
    root swung by the shortest arc onto its T-pose direction (spine and neck up, clavicles and arms out to
    their side, legs down, feet and toes forward), so that each joint keeps its twist. Both skeletons of a
    retarget are brought to this pose, the shared reference their twists are read against."""
    J = len(skeleton.names)
    off = np.asarray(skeleton.offsets, np.float64)
    L = np.tile(np.eye(3), (J, 1, 1)) if start is None else _matrix(start)
    G0, P0 = np.zeros((J, 3, 3)), np.zeros((J, 3))
    for j, par in enumerate(skeleton.parents):
        G0[j] = L[j] if par < 0 else G0[par] @ L[j]
        P0[j] = off[j] if par < 0 else P0[par] + G0[par] @ off[j]
    fwd, left, up = _body_axes(P0, m)
    target = {"spine": up, "chest": up, "neck": up, **{f"{b}_{s}": sgn * left for s, sgn in (("l", 1), ("r", -1))
                                                       for b in ("clavicle", "upper_arm", "forearm")},
              **{f"{b}_{s}": -up for s in "lr" for b in ("thigh", "shin")}, "foot_l": fwd, "foot_r": fwd}
    child = {}
    for c, kids in CHILD.items():
        if c in m:
            k = _first(m, kids, P0, m[c])
            if k is not None:
                child[m[c]] = (c, G0[m[c]].T @ (P0[k] - P0[m[c]]))  # the child in the joint's own frame
    G, P = np.zeros_like(G0), np.zeros_like(P0)
    for j, par in enumerate(skeleton.parents):
        G[j] = G0[j] if par < 0 else G[par] @ L[j]
        P[j] = P0[j] if par < 0 else P[par] + G[par] @ off[j]
        if j in child and child[j][0] in target:
            G[j] = _shortest_arc(G[j] @ child[j][1], target[child[j][0]]) @ G[j]
    return G, P, (fwd, left, up)


def plan_retarget(source: Skeleton, source_match: SkeletonMatch, model: Skeleton, model_match: SkeletonMatch,
                  source_start=None, model_start=None) -> RetargetPlan:
    """The plan for ``source`` (a prepared skeleton in cm: the canonical root at index 0) onto ``model``;
    ``*_start``: local rotations ``(J, 4)`` of a standing pose where the rest pose is not one (the skeleton
    families' ``reference_pose``)."""
    ms = {c: source.names.index(n) for c, n in source_match.joints if n in source.names}
    mm = {c: model.names.index(n) for c, n in model_match.joints}
    Gs, ps, (fs, ls, _) = reference_pose(source, ms, source_start)
    Gm, pm, (fm, lm, _) = reference_pose(model, mm, model_start)
    Jm = len(model.names)
    kind = np.full(Jm, KIND_REST, np.int32)
    src = np.zeros(Jm, np.int32)
    child = np.zeros(Jm, np.int32)
    axis = np.zeros((Jm, 3))
    mframe = np.tile(np.eye(3), (Jm, 1, 1))
    leaf = np.tile(np.eye(3), (Jm, 1, 1))
    by_model = {j: c for c, j in mm.items()}
    for j, parent in enumerate(model.parents):
        c = by_model.get(j)
        if c is None or c not in ms:  # no counterpart in the file: the model's reference pose, locally
            leaf[j] = Gm[j] if parent < 0 else Gm[parent].T @ Gm[j]
            continue
        src[j] = ms[c]
        a_s, a_m = (ls, lm) if c in SIDE_AXIS else (fs, fm)
        if c == "root":
            kind[j] = KIND_ROOT
            continue
        kids = CHILD.get(c)
        if kids is not None:
            cs, cm = _first(ms, kids, ps, ms[c]), _first(mm, kids, pm, j)
            if cs is not None and cm is not None:
                # the file's axis carried by its joint (in the joint's frame at the reference); the model's
                # frame at the reference, back to its joint's rotation
                kind[j], child[j], axis[j] = KIND_BONE, cs, Gs[ms[c]].T @ a_s
                mframe[j] = _frame(pm[cm] - pm[j], a_m, np).T @ Gm[j]
                continue
        kind[j] = KIND_LEAF
        leaf[j] = Gs[ms[c]].T @ Gm[j]
    up = ("spine", "chest", "neck", "head")
    root_m = mm["root"]
    spine_s, spine_m = _first(ms, up, ps, ms["root"]), _first(mm, up, pm, root_m)
    mframe[root_m] = _frame(pm[mm["thigh_l"]] - pm[mm["thigh_r"]], pm[spine_m] - pm[root_m], np).T @ Gm[root_m]
    model_of = {ms[c]: mm[c] for c in ms if c in mm and kind[mm[c]] != KIND_REST}
    ancestor = np.zeros(len(source.names), np.int32)
    for j, parent in enumerate(source.parents):  # parents come first
        ancestor[j] = model_of[j] if j in model_of else (ancestor[parent] if parent >= 0 else root_m)
    legs = lambda p, m: np.mean([np.linalg.norm(p[m[f"shin_{s}"]] - p[m[f"thigh_{s}"]]) +  # noqa: E731
                                 np.linalg.norm(p[m[f"foot_{s}"]] - p[m[f"shin_{s}"]]) for s in "lr"])
    t = lambda a: tuple(int(v) for v in a)  # noqa: E731
    return RetargetPlan(kind=t(kind), src=t(src), child=t(child),
                        root_joints=(ms["thigh_l"], ms["thigh_r"], ms["root"], spine_s),
                        model_parents=tuple(model.parents), ancestor=t(ancestor),
                        axis=axis.astype(np.float32), model_frame=mframe.astype(np.float32),
                        leaf=leaf.astype(np.float32), ratio=np.float32(legs(pm, mm) / legs(ps, ms)))


def onto_model_rotations(plan: RetargetPlan, gq, gp):
    """The model skeleton's local rotations ``(..., Jm, 4)`` and root position ``(..., 3)`` (cm) for the file's
    global rotations ``gq (..., Js, 4)`` and positions ``gp (..., Js, 3)`` (cm)."""
    R = rot.to_matrix(gq)
    src, child = np.asarray(plan.src), np.asarray(plan.child)
    Rsrc = R[..., src, :, :]
    p = gp[..., child, :] - gp[..., src, :]
    q = jnp.einsum("...jab,jb->...ja", Rsrc, jnp.asarray(plan.axis, gp.dtype))
    mframe = jnp.asarray(plan.model_frame, gp.dtype)
    bone = _frame(p, q) @ mframe
    leaf = Rsrc @ jnp.asarray(plan.leaf, gp.dtype)
    tl, tr, r, sp = (gp[..., i, :] for i in plan.root_joints)
    root = _frame(tl - tr, sp - r)[..., None, :, :] @ mframe
    kind = np.asarray(plan.kind)[:, None, None]
    G = jnp.where(kind == KIND_BONE, bone, jnp.where(kind == KIND_LEAF, leaf, root))
    glob = []
    for j, parent in enumerate(plan.model_parents):  # joints the file lacks keep the reference pose's local rotation
        if plan.kind[j] == KIND_REST:
            ref = jnp.broadcast_to(jnp.asarray(plan.leaf[j], gp.dtype), G.shape[:-3] + (3, 3))
            glob.append(glob[parent] @ ref if parent >= 0 else ref)
        else:
            glob.append(G[..., j, :, :])
    G = jnp.stack(glob, axis=-3)
    par = np.array([max(p_, 0) for p_ in plan.model_parents])
    is_root = np.array([p_ < 0 for p_ in plan.model_parents])[:, None, None]
    local = jnp.where(is_root, G, jnp.swapaxes(G[..., par, :, :], -1, -2) @ G)
    return rot.from_matrix(local), gp[..., plan.root_joints[2], :] * plan.ratio


def back_rotations(plan: RetargetPlan, model_in, model_out, gq, parents):
    """The file's local rotations ``(..., Js, 4)`` after the model's change: ``model_in`` and ``model_out``
    are the model skeleton's global rotations ``(..., Jm, 4)`` (the retargeted input and the model's
    output, already at the file's frames), ``gq (..., Js, 4)`` the file's global rotations."""
    delta = rot.mul(model_out, rot.conj(model_in))[..., np.asarray(plan.ancestor), :]
    G = rot.mul(delta, gq)
    par = np.array([max(p, 0) for p in parents])
    is_root = np.array([p < 0 for p in parents])[:, None]
    return jnp.where(is_root, G, rot.inv_mul(G[..., par, :], G))


_onto_jit = jax.jit(onto_model_rotations)
_back_jit = jax.jit(back_rotations, static_argnames=("parents",))


@dataclasses.dataclass
class Retargeting:
    """One file's motion onto a model skeleton, and the way back (made by :func:`retarget`).

    Attributes:
        original: the file's motion, as loaded.
        match: how its joints were matched, and its unit.
        prepared: the file's motion with the canonical root at index 0, in cm, at its own frame rate.
        plan: the :class:`RetargetPlan`.
        onto: the motion on the model's skeleton (cm, 30 fps).
    """

    original: Motion
    match: SkeletonMatch
    prepared: Motion
    plan: RetargetPlan
    onto: Motion
    model_profile: object = None

    def back(self, decoded: Motion, lock_feet: bool = True) -> Motion:
        """The model's output ``decoded`` (on the model's skeleton, cm, 30 fps, the same start as
        :attr:`onto`) on the file's own rig, in its units and at its frame rate. With ``lock_feet`` the rig's
        feet are then locked (:func:`~jaxcontact.representation.footlock.lock_motion`) on the frames where the
        model's output has them planted (its contact labels), since bone directions carried onto other
        proportions let a planted foot slide."""
        src = self.prepared
        F = decoded.num_frames
        # as many frames as the file when the output is as long as the retargeted input (the file's last
        # frames after the last 30 fps frame hold its change), else the output's span at the file's rate
        Fs = src.num_frames if F == self.onto.num_frames else int(round((F - 1) * src.fps / decoded.fps)) + 1
        t = np.arange(Fs) * (decoded.fps / src.fps)  # each file frame's time in model frames
        i0 = np.minimum(np.floor(t).astype(int), F - 1)
        i1 = np.minimum(i0 + 1, F - 1)
        a = np.clip(t - i0, 0.0, 1.0).astype(np.float32)
        k = np.minimum(np.arange(Fs), src.num_frames - 1)  # the file's frames (the last held if longer)
        mi, mo = self.onto.global_transforms()[0], decoded.global_transforms()[0]
        pick = lambda x, i: x[np.minimum(i, x.shape[0] - 1)]  # noqa: E731
        slerp = lambda x: np.asarray(rot.slerp(pick(x, i0), pick(x, i1), np.broadcast_to(a[:, None], (Fs, x.shape[1]))))  # noqa: E731
        model_in, model_out = slerp(mi), slerp(mo)
        gq = src.global_transforms()[0][k]
        lq = np.asarray(_back_jit(self.plan, model_in, model_out, gq, parents=tuple(src.skeleton.parents)))
        trans = np.array(src.translations[k], np.float64)
        lerp = lambda x: pick(x, i0) * (1 - a[:, None]) + pick(x, i1) * a[:, None]  # noqa: E731
        root_change = lerp(np.asarray(decoded.translations[:, 0], np.float64)) - lerp(np.asarray(self.onto.translations[:, 0], np.float64))
        trans[:, 0] += root_change / float(self.plan.ratio)
        s = self.match.scale
        skel = src.skeleton
        out = Motion(Skeleton(skel.names, skel.parents, np.asarray(skel.offsets) / s,
                              tuple((j, tuple(v / s for v in off)) for j, off in skel.end_sites)),
                     lq, trans / s, src.frame_time, src.channels)
        if lock_feet:
            out = self._locked(out, decoded, i0, a)
        return onto_skeleton(self.original, out)

    def _locked(self, out: Motion, decoded: Motion, i0, a) -> Motion:
        from .clip import encode_motion
        from .footlock import HALF_LIFE, RADIUS_CM, lock_motion

        planted = encode_motion(decoded, self.model_profile).contacts  # (F, 2) at 30 fps
        nearest = np.minimum(i0 + (a > 0.5), len(planted) - 1)
        profile = self.match.profile()
        return lock_motion(out, profile.foot_indices(out.skeleton), planted[nearest],
                           half_life=HALF_LIFE * out.fps / FPS, radius=RADIUS_CM / self.match.scale)


def family_start(skeleton: Skeleton, family: str):
    """The family's standing pose as local rotations ``(J, 4)`` of ``skeleton`` (None where the family's rest
    pose is one; joints it does not name: identity)."""
    from ..core.skeleton_map import skeleton_families

    fam = skeleton_families().get(family)
    if fam is None or not fam.reference:
        return None
    ref = dict(fam.reference)
    return np.array([ref.get(n, (1.0, 0.0, 0.0, 0.0)) for n in skeleton.names], np.float64)


def retarget(motion: Motion, model: Skeleton, model_match: SkeletonMatch, match: SkeletonMatch | None = None,
             source: str = "motion") -> Retargeting:
    """``motion`` (any matched skeleton) onto ``model`` (a prepared skeleton in cm), at 30 fps."""
    match = match or match_skeleton(motion.skeleton, source=source)
    prepared = prepare(motion, match.profile(), fps=motion.fps)
    plan = plan_retarget(prepared.skeleton, match, model, model_match, family_start(prepared.skeleton, match.family),
                         family_start(model, model_match.family))
    at30 = resample(prepared, FPS)
    gq, gp = at30.global_transforms()
    lq, root = _onto_jit(plan, gq, gp)
    F = at30.num_frames
    trans = np.tile(np.asarray(model.offsets, np.float32), (F, 1, 1))
    trans[:, 0] = np.asarray(root)
    onto = Motion(model, np.asarray(lq), trans, 1.0 / FPS, default_channels(model))
    return Retargeting(original=motion, match=match, prepared=prepared, plan=plan, onto=onto,
                       model_profile=model_match.profile())
