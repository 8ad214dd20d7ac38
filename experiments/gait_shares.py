"""Do the contact labels walk and run? Double-support and flight shares of the labels (supplement Eq. 2),
per dataset and gait, for the bundled rule, the paper's literal values and a grid around them.

    python experiments/gait_shares.py

What gait is known to look like (the references of the table): a walk at a comfortable speed spends about
60 % of each leg's cycle in stance and has two double-support periods of about 10 % of the cycle each
(about 20 % double support), with no flight (Perry & Burnfield, *Gait Analysis*, 2nd ed., 2010, ch. 1);
slower walks have more double support. A run has no double support and two flight phases per stride, and
its stance share falls below 50 % as speed rises (Novacheck, "The biomechanics of running", *Gait &
Posture* 7, 1998).

Shares are per frame, over the clips' frames: double support = both legs in contact, flight = neither,
stance = one leg's share in contact (mean of the legs). Clips: the straight walks (`walk`) and runs
(`run`, and dataset 1's `dash`) of Bandai-Namco 1 and 2, all styles, training split only for the choice
(validation and test takes are shown apart), and 100STYLE's Neutral_FW (walk) and Neutral_FR (run).

The rule is chosen on the Bandai training walks and runs by a criterion fixed before the numbers were
read: among the grid's rules, the one that minimises |double support of normal-style walks − 0.20| +
flight share of normal-style walks + double support of normal-style runs; the paper's literal rule and the
bundled one stay in the table. Writes experiments/results/representation/gait-shares/result.json and
docs/gait_shares.md.
"""

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import bandai_folders, record_run, write_json  # noqa: E402

from jaxcontact import datasets as D  # noqa: E402
from jaxcontact import load_bvh  # noqa: E402
from jaxcontact.representation import contacts as ct  # noqa: E402
from jaxcontact.core.profiles import get_profile  # noqa: E402
from jaxcontact.representation.clip import encode_motion  # noqa: E402
from jaxcontact.representation.features import FLOOR_SOFTNESS, joint_index  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "experiments" / "results" / "representation" / "gait-shares"
# (eps_v cm² per 30 fps frame, eps_h cm, height above the joint's rest height?)
BUNDLED = (ct.EPS_V, ct.EPS_H, True)
PAPER = (ct.PAPER_EPS_V, ct.PAPER_EPS_H, False)
GRID = [PAPER, (ct.PAPER_EPS_V, ct.PAPER_EPS_H, True)] + [(v, h, True) for v in (0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0, 16.0)
                                                          for h in (3.0, 5.0, 10.0)]
GAITS = {"walk": ("walk",), "run": ("run", "dash")}
KNOWN = {"walk": {"double_support": "about 0.20 (two periods of about 0.10 of the cycle)", "flight": "0",
                  "stance": "about 0.60"},
         "run": {"double_support": "0", "flight": "> 0 (two flight phases per stride)", "stance": "below 0.50"}}


def lowest(features, feet):
    """Per leg, the lower of its ankle's and toe's heights above their rest heights ``(F, 2)`` (cm)."""
    h = features[:, list(feet), 1].astype(np.float64)
    h = h - h.min(0) + FLOOR_SOFTNESS * np.log(np.mean(np.exp(-(h - h.min(0)) / FLOOR_SOFTNESS), axis=0))
    return np.stack([h[:, :2].min(-1), h[:, 2:].min(-1)], axis=-1)


def labels(features, feet, rule):
    """Eq. 2 in float64 numpy from the representation (height feature 1, displacement features 3:6), as
    :func:`jaxcontact.representation.contacts.feature_contacts` computes it (checked below for the bundled rule)."""
    eps_v, eps_h, relative = rule
    f = features[:, list(feet)].astype(np.float64)  # (F, 4, 12)
    sq = np.sum(f[..., 3:6] ** 2, axis=-1)
    h = f[..., 1]
    if relative:
        h = h + FLOOR_SOFTNESS * np.log(np.mean(np.exp(-(h - h.min(0)) / FLOOR_SOFTNESS), axis=0)) - h.min(0)
    c = (sq < eps_v) & (h < eps_h)
    return np.stack([c[:, 0] | c[:, 1], c[:, 2] | c[:, 3]], axis=-1)


def shares(c):
    both, none = c.all(-1), ~c.any(-1)
    return {"double_support": float(both.mean()), "flight": float(none.mean()), "stance": float(c.mean())}


def pooled(clips, heights=None):
    """Frame-weighted shares over clips (a list of (F, 2) label arrays); with ``heights`` (each clip's
    :func:`lowest`), the median height of the foot at the labelled touch-downs and the share of contact
    frames whose foot is more than 3 cm above its rest height (a foot in the air labelled in contact)."""
    c = np.concatenate(clips)
    out = {**shares(c), "clips": len(clips), "frames": int(len(c))}
    if heights is not None:
        h = np.concatenate(heights)
        td = np.concatenate([hh[1:][(cc[1:] & ~cc[:-1])] for cc, hh in zip(clips, heights)])
        out["touch_down_height_cm_median"] = float(np.median(td)) if len(td) else None
        out["contact_frames_above_3cm"] = float((h[c] > 3.0).mean()) if c.any() else None
    return out


def main():
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig())
    feet = joint_index(ds.skeleton, get_profile(ds.profile)).feet
    split_name = {0: "train", 1: "test"}
    groups = {}  # (source, gait, style class, split) -> list of clip indices
    speeds = {}
    for c, s in enumerate(ds.sources):
        gait = next((g for g, names in GAITS.items() if s.content in names), None)
        if gait is None:
            continue
        src = "Bandai-Namco 1" if "bandai-namco-1" in s.path else "Bandai-Namco 2"
        kind = "normal" if s.style == "normal" else "other styles"
        groups.setdefault((src, gait, kind, split_name[int(ds.test[c])]), []).append(c)
        sl = ds.clip_slice(c)
        speeds[c] = float(np.mean(np.linalg.norm(ds.hip[sl, :2], axis=-1)) * 30.0 / 100.0)  # m/s
    # the numpy rule reproduces the dataset's own labels
    for c in list(speeds)[:50]:
        sl = ds.clip_slice(c)
        if not np.array_equal(labels(ds.features[sl], feet, BUNDLED), ds.contacts[sl].astype(bool)):
            sys.exit(f"labels() differs from the dataset's labels on {ds.sources[c].path}")
    mocap = D.mocap_dir() / "100style-excerpt"
    style100 = {}
    for name, gait in (("Neutral_FW", "walk"), ("Neutral_FR", "run")):
        clip = encode_motion(load_bvh(mocap / f"{name}.bvh"), source=name)
        style100[gait] = (name, np.asarray(clip.features), clip.joint_index().feet,
                          float(np.mean(np.linalg.norm(np.asarray(clip.hip)[:, :2], axis=-1)) * 30.0 / 100.0))

    rows = []
    for rule in GRID:
        row = {"eps_v": rule[0], "eps_h": rule[1], "height": "above rest" if rule[2] else "absolute",
               "bundled": rule == BUNDLED, "paper": rule == PAPER, "groups": []}
        for key in sorted(groups):
            ids = groups[key]
            got = pooled([labels(ds.features[ds.clip_slice(c)], feet, rule) for c in ids],
                         [lowest(ds.features[ds.clip_slice(c)], feet) for c in ids])
            got["mean_speed_m_s"] = float(np.mean([speeds[c] for c in ids]))
            row["groups"].append({"source": key[0], "gait": key[1], "styles": key[2], "split": key[3], **got})
        for gait, (name, feats, ft, speed) in style100.items():
            got = pooled([labels(feats, ft, rule)], [lowest(feats, ft)])
            row["groups"].append({"source": "100STYLE", "gait": gait, "styles": name, "split": "all",
                                  **got, "mean_speed_m_s": speed})
        # the choice: Bandai training takes of the normal style only
        sel = lambda gait: [labels(ds.features[ds.clip_slice(c)], feet, rule)  # noqa: E731
                            for k, ids in groups.items() if k[1] == gait and k[2] == "normal" and k[3] == "train"
                            for c in ids]
        w, r = pooled(sel("walk")), pooled(sel("run"))
        row["criterion"] = abs(w["double_support"] - 0.20) + w["flight"] + r["double_support"]
        rows.append(row)
    best = min(rows, key=lambda r: r["criterion"])
    best["chosen"] = True
    out = {"command": "python experiments/gait_shares.py", "known_gait": KNOWN,
           "references": ["J. Perry, J. M. Burnfield, Gait Analysis: Normal and Pathological Function, 2nd ed., 2010, ch. 1",
                          "T. F. Novacheck, The biomechanics of running, Gait & Posture 7 (1998) 77-95"],
           "criterion": "|DS(normal walks) - 0.20| + flight(normal walks) + DS(normal runs), Bandai training takes",
           "chosen": {"eps_v": best["eps_v"], "eps_h": best["eps_h"], "height": best["height"]},
           "rows": rows}
    OUT.mkdir(parents=True, exist_ok=True)
    write_json(OUT / "result.json", out)
    walk = lambda r: next(g for g in r["groups"] if (g["source"], g["gait"], g["styles"], g["split"])  # noqa: E731
                          == ("Bandai-Namco 2", "walk", "normal", "train"))
    record_run("representation", "gait-shares", status="study", command=out["command"],
               recipe="double-support and flight shares of the contact labels per dataset and gait, for the bundled "
                      "rule, the paper's literal values and a grid; a rule chosen on training takes by a fixed criterion",
               headline="Bandai 2 normal-style training walks, stance / double support / flight: " + "; ".join(
                   f"{name} {walk(r)['stance']:.3f} / {walk(r)['double_support']:.3f} / {walk(r)['flight']:.3f}"
                   for name, r in (("bundled rule", next(r for r in rows if r["bundled"])),
                                   (f"chosen ({best['eps_v']:g} cm², {best['eps_h']:g} cm)", best))))
    shown = {"rows": [r for r in rows if r["bundled"] or r["paper"] or r.get("chosen")]}
    (ROOT / "docs" / "gait_shares.md").write_text(DOC.format(table=table(shown), **out["chosen"]))
    print(table(out))


DOC = """# Do the contact labels walk and run?

Generated by `python experiments/gait_shares.py` (every rule of the grid in
`experiments/results/representation/gait-shares/result.json`).

Known gait (the references): a walk has about 20 % double support (two periods of about 10 % of the
cycle), no flight and about 60 % stance per leg; a run has no double support and two flight phases per
stride (J. Perry, J. M. Burnfield, *Gait Analysis*, 2nd ed., 2010, ch. 1; T. F. Novacheck, "The
biomechanics of running", *Gait & Posture* 7, 1998).

Shares per frame over the clips' frames: double support = both legs labelled in contact, flight = neither,
stance = one leg's share (mean of the two legs). Touch-down height: the median over labelled touch-downs of
the lower of the ankle's and toe's heights above their rest heights (near 0 when a touch-down is on the
floor). The rule was chosen on the Bandai-Namco training takes by a criterion fixed before the numbers were
read: the smallest |double support of normal-style walks − 0.20| + flight of normal-style walks + double
support of normal-style runs. Chosen: ε_v = {eps_v:g} cm² per 30 fps frame, ε_H = {eps_h:g} cm {height}.

The bundled models were trained on the bundled rule (ε_v = 1 cm², ε_H = 5 cm above rest): its walks have
almost no double support and a few per cent of flight, which no walk has. The paper's literal values
(ε_v = 0.02 cm², ε_H = 10 cm absolute) label a third of a walk as stance and a quarter as flight.
{table}
"""


def table(out):
    lines = []
    for r in out["rows"]:
        tag = " (bundled)" if r["bundled"] else " (paper, literal)" if r["paper"] else ""
        tag += " **chosen**" if r.get("chosen") else ""
        lines.append(f"\nε_v {r['eps_v']:g}, ε_H {r['eps_h']:g} {r['height']}{tag}; criterion {r['criterion']:.3f}")
        lines.append("| source | gait | styles | split | clips | speed m/s | stance | double support | flight "
                     "| touch-down height cm | contact frames > 3 cm up |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for g in r["groups"]:
            lines.append(f"| {g['source']} | {g['gait']} | {g['styles']} | {g['split']} | {g['clips']} | "
                         f"{g['mean_speed_m_s']:.2f} | {g['stance']:.3f} | {g['double_support']:.3f} | {g['flight']:.3f} | "
                         f"{g['touch_down_height_cm_median']:.1f} | {g['contact_frames_above_3cm']:.3f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
