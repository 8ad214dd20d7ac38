"""Which joint of a file is which body part, and what length unit the file is in.

Skeleton families are described as data (``jaxcontact/data/skeletons/*.json``): each maps the canonical
joints (:data:`CANONICAL`: the root, a spine chain, neck, head and, per side, clavicle, upper arm, forearm,
hand, thigh, shin, foot and toe) to that family's joint names. :func:`match_skeleton` normalises the
file's names (namespace prefixes such as ``mixamorig:``, case, separators and side tokens: ``Left``,
``L_``, ``_l``, ``.L``), matches them against every family, checks the hierarchy (each chain in order from
the root, the legs complete, left and right distinct) and infers the unit from the body: the leg (thigh to
foot) read in each candidate unit, kept when it falls in an adult's range. A user mapping
(``--skeleton-map FILE.json``) gives or overrides any joint.

The same name means different things in different families, which is why a file is matched against
whole families rather than a list of synonyms: ``LeftShoulder`` is the clavicle in CMU and Mixamo rigs but
the upper arm in 100STYLE (whose ``LeftHip`` is the thigh), and SMPL's ``left_foot`` is the toe.
"""

from __future__ import annotations

import dataclasses
import json
import re
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from .skeleton import Skeleton

__all__ = ["CANONICAL", "REQUIRED", "LEG_JOINTS", "UNITS", "ADULT_LEG_CM", "SkeletonError", "SkeletonMatch",
           "skeleton_families", "normalise_name", "match_skeleton", "infer_units", "load_skeleton_map", "rest_positions"]

SIDED = ("clavicle", "upper_arm", "forearm", "hand", "thigh", "shin", "foot", "toe")
CANONICAL = ("root", "spine", "chest", "neck", "head") + tuple(f"{p}_{s}" for s in "lr" for p in SIDED)
LEG_JOINTS = tuple(f"{p}_{s}" for s in "lr" for p in ("thigh", "shin", "foot", "toe"))
# what every model command needs; the spine, chest, neck and clavicles are found from the hierarchy
# when their names are not known, and a missing clavicle or neck is allowed
REQUIRED = ("root", "head") + LEG_JOINTS + tuple(f"{p}_{s}" for s in "lr" for p in ("upper_arm", "forearm", "hand"))
OPTIONAL = ("spine", "chest", "neck", "clavicle_l", "clavicle_r")
CHAINS = (("root", "spine", "chest", "neck", "head"),
          ("chest", "clavicle_l", "upper_arm_l", "forearm_l", "hand_l"),
          ("chest", "clavicle_r", "upper_arm_r", "forearm_r", "hand_r"),
          ("root", "thigh_l", "shin_l", "foot_l", "toe_l"),
          ("root", "thigh_r", "shin_r", "foot_r", "toe_r"))

# centimetres per file unit. "cmu" is the CMU ASF files' length unit, 1/0.45 inch (5.6444 cm; 5.644 as
# measured on the shared Xia/CMU clips: 14.65 units of leg for an 82.7 cm leg)
UNITS = {"mm": 0.1, "cm": 1.0, "inch": 2.54, "cmu": 5.644, "ft": 30.48, "m": 100.0}
# an adult's thigh + shin. The shared data: 80.1 cm (Bandai-Namco), 82.7 cm (Xia/CMU), 86.96 cm (100STYLE).
# The range is narrower (a ratio of 2.09) than the closest two candidate units (inch and cmu, 2.22), so at
# most one unit reads a leg as an adult's.
ADULT_LEG_CM = (55.0, 115.0)


class SkeletonError(ValueError):
    """A skeleton whose legs (or other required joints) cannot be mapped; the message names them."""


@dataclasses.dataclass(frozen=True)
class Family:
    name: str
    description: str
    joints: tuple[tuple[str, str], ...]  # (canonical, the family's joint name)
    unit: str  # the unit the family's own data is stored in, used when a profile is asked for by name
    reference: tuple[tuple[str, tuple[float, ...]], ...] = ()  # local rotations of a standing pose, when the rest pose is not one


@lru_cache(maxsize=None)
def skeleton_families() -> dict[str, Family]:
    """The skeleton families shipped as data, by name."""
    out = {}
    folder = resources.files("jaxcontact") / "data" / "skeletons"
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if not entry.name.endswith(".json"):
            continue
        doc = json.loads(entry.read_text())
        unknown = set(doc["joints"]) - set(CANONICAL)
        if unknown:
            raise ValueError(f"{entry.name}: unknown canonical joints {sorted(unknown)}")
        ref = doc.get("reference_pose", {}).get("rotations", {})
        out[doc["name"]] = Family(doc["name"], doc["description"], tuple(doc["joints"].items()), doc["unit"],
                                  tuple((n, tuple(q)) for n, q in ref.items()))
    return out


_SIDE = {"left": "l", "l": "l", "right": "r", "r": "r"}
_TOKEN = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")


def normalise_name(name: str) -> tuple[str | None, str]:
    """``(side, core)`` of a joint name: namespaces dropped (``mixamorig:``, ``Armature|``), split into
    words at separators and case changes, a side word (``Left``/``L``/``right``/``r``) taken from the start
    or the end, the rest joined in lower case. ``UpperLeg_L``, ``LeftUpperLeg``, ``l_upper_leg`` and
    ``mixamorig:LeftUpperLeg`` all give ``("l", "upperleg")``."""
    base = re.split(r"[:|]", name)[-1]
    words = [w.lower() for w in _TOKEN.findall(base)]
    side = None
    if len(words) > 1 and words[0] in _SIDE:
        side = _SIDE[words.pop(0)]
    elif len(words) > 1 and words[-1] in _SIDE:
        side = _SIDE[words.pop()]
    return side, "".join(words)


def rest_positions(skeleton: Skeleton) -> np.ndarray:
    """``(J, 3)`` joint positions of the rest pose (offsets summed from the root; float64, file units)."""
    off = np.asarray(skeleton.offsets, np.float64)
    p = np.zeros_like(off)
    for j, parent in enumerate(skeleton.parents):
        p[j] = off[j] + (p[parent] if parent >= 0 else 0.0)
    return p


@dataclasses.dataclass(frozen=True)
class SkeletonMatch:
    """What :func:`match_skeleton` found.

    Attributes:
        family: the skeleton family whose names matched best (``"map"`` when a user map gave every joint).
        joints: ``(canonical, file joint)`` pairs, in :data:`CANONICAL` order, for the joints found.
        how: per canonical joint found, ``"name"`` (the family's name), ``"map"`` (the user's map) or
            ``"hierarchy"`` (found from the other joints, e.g. the clavicles' common parent as the chest).
        missing: canonical joints not found (never one of :data:`REQUIRED`; those raise).
        leftover: the file's joints that no canonical joint maps to (fingers, extra spine joints, props).
        unit, scale: the length unit and centimetres per file unit.
        unit_reason: how the unit was chosen, in words.
        leg_length: thigh + shin at rest, in file units.
        notes: anything a user should know (a left/right that looks swapped, an ambiguous name).
    """

    family: str
    joints: tuple[tuple[str, str], ...]
    how: tuple[tuple[str, str], ...]
    missing: tuple[str, ...]
    leftover: tuple[str, ...]
    unit: str
    scale: float
    unit_reason: str
    leg_length: float
    notes: tuple[str, ...] = ()

    @property
    def mapping(self) -> dict[str, str]:
        return dict(self.joints)

    def profile(self):
        """The :class:`~jaxcontact.core.profiles.SkeletonProfile` the representation uses (named joints and
        the inferred unit)."""
        from .profiles import SkeletonProfile

        j = self.mapping
        return SkeletonProfile(name=self.family, root=j["root"], scale=self.scale,
                               feet=((j["foot_l"], j["toe_l"]), (j["foot_r"], j["toe_r"])),
                               hips=(j["thigh_l"], j["thigh_r"]), shoulders=(j["upper_arm_l"], j["upper_arm_r"]),
                               hands=(j["hand_l"], j["hand_r"]), head=j["head"])

    def to_dict(self) -> dict:
        return {"family": self.family, "joints": self.mapping, "found_by": dict(self.how), "missing": list(self.missing),
                "leftover": list(self.leftover), "unit": self.unit, "cm_per_unit": self.scale,
                "unit_reason": self.unit_reason, "leg_length": self.leg_length, "notes": list(self.notes)}


def load_skeleton_map(path) -> dict[str, str]:
    """A user's mapping from a JSON file: ``{"thigh_l": "LThigh", ...}`` (canonical joint → file joint);
    a clear error for unknown canonical names or values that are not strings."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON ({e.msg}, line {e.lineno})") from None
    if not isinstance(doc, dict) or not all(isinstance(v, str) for v in doc.values()):
        raise ValueError(f"{path}: a skeleton map is a JSON object of canonical joint → joint name (strings)")
    unknown = sorted(set(doc) - set(CANONICAL))
    if unknown:
        raise ValueError(f"{path}: unknown canonical joints {unknown}; the canonical joints are {list(CANONICAL)}")
    return doc


def _ancestors(parents, j) -> list[int]:
    out = []
    while parents[j] >= 0:
        j = parents[j]
        out.append(j)
    return out


def _by_names(skeleton: Skeleton, family: Family) -> tuple[dict[str, int], list[str]]:
    keys: dict[tuple, list[int]] = {}
    for j, n in enumerate(skeleton.names):
        keys.setdefault(normalise_name(n), []).append(j)
    found, notes = {}, []
    for canon, name in family.joints:
        hits = keys.get(normalise_name(name), [])
        if len(hits) > 1:
            notes.append(f"{canon}: several joints read as {name!r} ({[skeleton.names[h] for h in hits]}); took the first")
        if hits:
            found[canon] = hits[0]
    return found, notes


def _complete(skeleton: Skeleton, found: dict[str, int], how: dict[str, str]) -> list[str]:
    """Fill the spine, chest, neck and clavicles from the hierarchy where their names were not found (or
    are not on the chains), and drop joints that break a chain; returns what it did, in words."""
    parents, names = skeleton.parents, skeleton.names
    notes = []

    def anc(c):
        return _ancestors(parents, found[c])

    # the chest is the joint both arms hang from: the clavicles' (else the upper arms') nearest common ancestor
    arms = [c for c in (("clavicle_l", "clavicle_r"), ("upper_arm_l", "upper_arm_r")) if all(x in found for x in c)]
    if arms:
        a, b = arms[0]
        common = [x for x in anc(a) if x in set(anc(b))]
        if common:
            chest = common[0]
            if found.get("chest") != chest:
                if "chest" in found:
                    notes.append(f"chest: {names[found['chest']]!r} is not where the arms meet; took {names[chest]!r}")
                found["chest"], how["chest"] = chest, "hierarchy"
    if "chest" in found and "root" in found and found["chest"] != found["root"]:
        path = [found["chest"]] + anc("chest")  # chest ... root
        if found["root"] in path:
            between = path[1: path.index(found["root"])]  # the joints strictly between the chest and the root
            if between and found.get("spine") not in between:
                found["spine"], how["spine"] = between[-1], "hierarchy"  # the first joint above the root
    for side in "lr":  # a clavicle: the upper arm's parent when it lies below the chest
        c, u = f"clavicle_{side}", f"upper_arm_{side}"
        if c not in found and u in found and "chest" in found:
            p = parents[found[u]]
            if p != found["chest"] and found["chest"] in _ancestors(parents, p):
                found[c], how[c] = p, "hierarchy"
    if "neck" not in found and "head" in found and "chest" in found:
        path = [found["head"]] + anc("head")
        if found["chest"] in path:
            between = path[1: path.index(found["chest"])]
            if between:
                found["neck"], how["neck"] = between[-1], "hierarchy"
    # every chain must run in order from the root; an optional joint off its chain is dropped
    for chain in CHAINS:
        present = [c for c in chain if c in found]
        for lo, hi in zip(present, present[1:]):
            if found[lo] not in _ancestors(parents, found[hi]):
                drop = hi if hi in OPTIONAL else lo if lo in OPTIONAL else None
                if drop is None:
                    raise SkeletonError(f"{names[found[hi]]!r} ({hi}) does not hang below {names[found[lo]]!r} ({lo})")
                notes.append(f"{drop}: {names[found[drop]]!r} is not on the chain {' → '.join(chain)}; left out")
                del found[drop]
                how.pop(drop, None)
                break
    return notes


def infer_units(skeleton: Skeleton, found: dict[str, int]) -> tuple[str, float, str, float]:
    """``(unit, cm per unit, reason, leg length in file units)`` from the rest leg (thigh to foot, each side,
    through any joints between): the one unit of :data:`UNITS` that reads it as an adult's (:data:`ADULT_LEG_CM`)."""
    leg = infer_leg(skeleton, found)
    lo, hi = ADULT_LEG_CM
    fits = [u for u, s in UNITS.items() if lo <= leg * s <= hi]
    reading = ", ".join(f"{leg * s:.4g} cm in {u}" for u, s in UNITS.items())
    if not fits:
        raise SkeletonError(f"cannot tell the length unit: the leg (thigh + shin) is {leg:.4g} file units "
                            f"({reading}), none an adult's {lo:g}-{hi:g} cm; give --units or --scale")
    u = fits[0]
    return u, UNITS[u], f"the leg (thigh + shin) is {leg:.4g} file units: {leg * UNITS[u]:.1f} cm in {u}, " \
                        f"the only unit that reads it as an adult's {lo:g}-{hi:g} cm", leg


def match_skeleton(skeleton: Skeleton, *, mapping: dict[str, str] | None = None, units: str | None = None,
                   scale: float | None = None, source: str = "skeleton") -> SkeletonMatch:
    """Map ``skeleton``'s joints onto :data:`CANONICAL` and infer its unit.

    Every family of :func:`skeleton_families` is tried; the one that maps the most joints with the required
    joints all present (and the hierarchy in order) wins. ``mapping`` (canonical → joint name) gives or
    overrides joints; ``units`` (a key of :data:`UNITS`) or ``scale`` (cm per file unit) overrides the
    inferred unit. A :class:`SkeletonError` names ``source``, the closest family and the joints missing."""
    names = skeleton.names
    if mapping:
        bad = [f"{c} → {n!r}" for c, n in mapping.items() if n not in names]
        if bad:
            raise SkeletonError(f"{source}: the skeleton map names joints the file lacks: {', '.join(bad)}")
        unknown = sorted(set(mapping) - set(CANONICAL))
        if unknown:
            raise SkeletonError(f"{source}: unknown canonical joints {unknown} in the skeleton map")
    best = None
    candidates = list(skeleton_families().values()) + ([Family("map", "the user's map", (), "cm")] if mapping else [])
    for fam in candidates:
        found, notes = _by_names(skeleton, fam)
        how = {c: "name" for c in found}
        for c, n in (mapping or {}).items():
            found[c], how[c] = names.index(n), "map"
        try:
            notes += _complete(skeleton, found, how)
        except SkeletonError as e:
            notes, found = [str(e)], {c: j for c, j in found.items() if c in REQUIRED}
            score = (0, len(found))
        else:
            score = (int(all(c in found for c in REQUIRED)), len(found))
        if best is None or score > best[0]:
            best = (score, fam, found, how, notes)
    (complete, _), fam, found, how, notes = best
    lacking = [c for c in REQUIRED if c not in found]
    if not complete:
        legs = [c for c in lacking if c in LEG_JOINTS]
        what = f"the legs cannot be mapped: {legs} not found" if legs else f"{lacking} not found"
        if not lacking:
            what = notes[0]
        raise SkeletonError(
            f"{source}: {what} ({len(names)} joints; closest family {fam.name!r}, whose names for them are "
            f"{[dict(fam.joints).get(c, c) for c in (legs or lacking)]}). Give the joints with --skeleton-map "
            f"FILE.json, e.g. {{\"{(legs or lacking or ['thigh_l'])[0]}\": \"<joint name>\"}}")
    ordered = tuple((c, names[found[c]]) for c in CANONICAL if c in found)
    p = rest_positions(skeleton)
    up = p[found["head"]] - p[found["root"]]
    fwd = (p[found["toe_l"]] + p[found["toe_r"]] - p[found["foot_l"]] - p[found["foot_r"]]) / 2
    left = np.cross(up, fwd)
    if float(np.dot(p[found["thigh_l"]] - p[found["thigh_r"]], left)) < 0:
        notes.append("the left thigh sits on the body's right in the rest pose (head up, toes forward): "
                     "left and right may be swapped")
    if scale is not None:
        u, s, why, leg = "given", float(scale), f"given: {float(scale):g} cm per file unit", infer_leg(skeleton, found)
    elif units is not None:
        if units not in UNITS:
            raise ValueError(f"unknown unit {units!r}; known: {sorted(UNITS)}")
        u, s, why, leg = units, UNITS[units], f"given: {units}", infer_leg(skeleton, found)
    else:
        try:
            u, s, why, leg = infer_units(skeleton, found)
        except SkeletonError as e:
            raise SkeletonError(f"{source}: {e}") from None
    mapped = set(found.values())
    leftover = tuple(n for j, n in enumerate(names) if j not in mapped)
    return SkeletonMatch(family=fam.name, joints=ordered, how=tuple((c, how[c]) for c, _ in ordered),
                         missing=tuple(c for c in CANONICAL if c not in found), leftover=leftover,
                         unit=u, scale=s, unit_reason=why, leg_length=leg, notes=tuple(notes))


def infer_leg(skeleton: Skeleton, found: dict[str, int]) -> float:
    """Thigh + shin at rest in file units (the mean of the two sides)."""
    p = rest_positions(skeleton)
    legs = [sum(float(np.linalg.norm(p[found[f"{b}_{s}"]] - p[found[f"{a}_{s}"]]))
                for a, b in (("thigh", "shin"), ("shin", "foot"))) for s in "lr"]
    return float(np.mean(legs))
