"""How far a real take's own floor moves: each walk's foot-joint rest heights (the contact rule's soft minimum of
each joint's height over the frames) measured on its first and its second half, and the largest of the four
joints' differences. It sets the scale of ``jaxcontact.pipeline.FLOOR_SINK_CM``, how far an edit may lower a foot
joint's rest height below its input's before the edit counts as pushing a foot through the floor.

    python experiments/floor_spread.py    # training and validation walks (never the test takes)

Writes ``experiments/results/control/floor-spread/result.json``.
"""

import numpy as np
from common import RESULTS, write_json
from control import walks

import jaxcontact as jc
from jaxcontact.representation.clip import encode_motion
from jaxcontact.representation.contacts import foot_rest_heights


def spread(path) -> float:
    clip = encode_motion(jc.load_bvh(path))
    p = np.asarray(clip.positions)
    feet = list(clip.joint_index().feet)
    half = len(p) // 2
    a, b = (np.asarray(foot_rest_heights(q, feet)) for q in (p[:half], p[half:]))
    return float(np.abs(a - b).max())


def main():
    result = {"command": "python experiments/floor_spread.py",
              "measure": "per walk, the largest over the four foot joints of |rest height of the first half - rest "
                         "height of the second half| (cm), rest heights as the contact labels take them"}
    for split in ("train", "val"):
        rows = [{"clip": src.path.split("/")[-1], "spread_cm": spread(src.path)} for src in walks(split)]
        s = np.array([r["spread_cm"] for r in rows])
        result[split] = {"walks": len(rows), "median_cm": float(np.median(s)), "p90_cm": float(np.quantile(s, 0.9)),
                         "max_cm": float(s.max()), "clips": rows}
        print(f"{split}: {len(rows)} walks, median {np.median(s):.2f} cm, 90th percentile {np.quantile(s, 0.9):.2f} cm, "
              f"max {s.max():.2f} cm")
    out = RESULTS / "control" / "floor-spread" / "result.json"
    write_json(out, result)
    write_json(out.parent / "run.json", {
        "study": "control", "run": "floor-spread", "status": "study", "command": result["command"],
        "recipe": "how far a real walk's own foot rest heights move between its two halves (the scale of "
                  "pipeline.FLOOR_SINK_CM)",
        "headline": f"train {result['train']['walks']} walks: median {result['train']['median_cm']:.2f} cm, max "
                    f"{result['train']['max_cm']:.2f} cm; val {result['val']['walks']}: median "
                    f"{result['val']['median_cm']:.2f} cm, max {result['val']['max_cm']:.2f} cm"})
    print(out)


if __name__ == "__main__":
    main()
