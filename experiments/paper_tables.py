"""Writes jaxcontact/data/paper_tables.json: the paper's result tables, read from the reference-numbers
section of the implementation spec (../shared/paper/spec.md §6) by jaxcontact.evaluation.paper.parse_spec.

    python experiments/paper_tables.py [--spec PATH]
"""

import argparse
import json
from pathlib import Path

from jaxcontact.evaluation.paper import parse_spec
from jaxcontact.io.storage import atomic_write

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, default=ROOT.parent / "shared" / "paper" / "spec.md")
    args = ap.parse_args()
    sections = parse_spec(args.spec.read_text())
    out = {"source": "shared/paper/spec.md, section 6 (reference numbers), from the paper and its supplement",
           "sections": sections}
    path = ROOT / "jaxcontact" / "data" / "paper_tables.json"
    atomic_write(path, (json.dumps(out, indent=1, ensure_ascii=False) + "\n").encode())
    print(f"wrote {path.relative_to(ROOT)}: {len(sections)} sections, "
          f"{sum(len(b['rows']) for s in sections.values() for b in s['blocks'])} rows")


if __name__ == "__main__":
    main()
