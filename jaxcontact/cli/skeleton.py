"""``jaxcontact skeleton FILE`` and the ``--skeleton-map`` / ``--units`` flags of the model commands."""

from __future__ import annotations

import json

from . import UsageError

__all__ = ["add_skeleton_flags", "skeleton_kw", "profile_of", "cmd_skeleton"]


def add_skeleton_flags(s) -> None:
    s.add_argument("--skeleton-map", metavar="FILE.json",
                   help="the input's joints as JSON, canonical joint → joint name (e.g. {\"thigh_l\": \"LThigh\"}); "
                        "gives or overrides what the names say (see `jaxcontact skeleton FILE`)")
    s.add_argument("--units", help="the input's length unit (mm, cm, inch, cmu, ft, m) or centimetres per file unit "
                                   "(default: inferred from the leg)")


def skeleton_kw(args) -> dict:
    """``skeleton_map`` and ``units`` for the ``*_motion`` functions, checked before any model loads."""
    from ..core.skeleton_map import UNITS, load_skeleton_map

    mapping = None
    if getattr(args, "skeleton_map", None):
        try:
            mapping = load_skeleton_map(args.skeleton_map)
        except (OSError, ValueError) as e:
            raise UsageError(f"--skeleton-map: {e}") from None
    units = getattr(args, "units", None)
    if units is not None and units not in UNITS:
        try:
            units = float(units)
        except ValueError:
            raise UsageError(f"--units: {units!r} is neither a unit ({', '.join(UNITS)}) nor a number") from None
        if not units > 0 or units == float("inf"):
            raise UsageError(f"--units: centimetres per file unit must be a positive number, got {args.units}")
    return {"skeleton_map": mapping, "units": units}


def _units_kw(units) -> dict:
    return {"units": units} if isinstance(units, str) or units is None else {"scale": units}


def profile_of(motion, skel: dict):
    """The skeleton profile of a written motion, read as its input was (the same map and unit)."""
    from ..core.profiles import detect_profile

    return detect_profile(motion.skeleton, mapping=skel["skeleton_map"], **_units_kw(skel["units"]))


def cmd_skeleton(args) -> int:
    from ..core.skeleton_map import CANONICAL, SkeletonError, match_skeleton
    from ..io.bvh import load_bvh

    kw = skeleton_kw(args)
    units = kw["units"]
    motion = load_bvh(args.file)
    try:
        m = match_skeleton(motion.skeleton, mapping=kw["skeleton_map"], source=str(args.file), **_units_kw(units))
    except SkeletonError as e:
        raise UsageError(str(e)) from None
    if args.json:
        print(json.dumps(m.to_dict(), indent=2))
        return 0
    how = dict(m.how)
    print(f"{args.file}: {len(motion.skeleton.names)} joints, read as the {m.family!r} family")
    width = max(len(c) for c in CANONICAL)
    for c, n in m.joints:
        print(f"  {c:<{width}}  {n}" + ("" if how[c] == "name" else f"  (by {how[c]})"))
    if m.missing:
        print(f"  not found: {', '.join(m.missing)} (optional; the model's own pose is used there)")
    print(f"  left over: {', '.join(m.leftover) if m.leftover else 'none'} (they keep the file's own motion)")
    print(f"  units: {m.unit}, {m.scale:g} cm per file unit — {m.unit_reason}")
    for note in m.notes:
        print(f"  note: {note}")
    return 0
