"""The paper's result tables as data.

``jaxcontact/data/paper_tables.json`` holds every table of the paper's main text and supplement, read by
:func:`parse_spec` from the reference-numbers section of the implementation spec (``shared/paper/spec.md``
§6, written from the paper and its supplement): ``python experiments/paper_tables.py`` writes it, and a test
checks that it is what the spec gives. Cells stay the strings the tables print; :func:`cell_value` reads them.
"""

from __future__ import annotations

import json
import re
from importlib import resources

__all__ = ["parse_spec", "load", "cell_value"]

_HEADING = re.compile(r"^### (6\.\d+) (.+?)(?: \[(.+?)\])?(?: \((.+)\))?\s*$")
_IK_LIST = re.compile(r"^IK post-processing alone \[(.+?)\] \((.+)\):\s*$")
_NUMBER = re.compile(r"^(-?\d+(?:\.\d+)?)(\*?)(?:\s*\((-?\d+(?:\.\d+)?)\))?(?:\s*\(sic\))?$")


def _row(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def parse_spec(text: str) -> dict:
    """The tables of the spec's §6 ("Reference numbers"): ``{section: {"title", "ref", "note", "blocks"}}``,
    each block ``{"caption", "columns", "rows"}`` with the cells as printed. Markdown tables become blocks; so
    do the two tables the spec writes as prose: the list of IK rows (§6.7, "IK post-processing alone") and the
    foot-velocity ablation's sentence (§6.6)."""
    lines = text.splitlines()
    try:
        start = next(i for i, l in enumerate(lines) if l.startswith("## 6."))
    except StopIteration:
        raise ValueError("no section '## 6.' (reference numbers) in the spec") from None
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    out: dict = {}
    section = None
    caption = ""
    i = start + 1
    while i < end:
        line = lines[i]
        m = _HEADING.match(line)
        if m:
            if m.group(2).startswith("Inconsistencies"):
                section = None
            else:
                section = m.group(1)
                out[section] = {"title": m.group(2).strip(), "ref": m.group(3), "note": m.group(4), "blocks": []}
            caption, i = "", i + 1
            continue
        if section is None:
            i += 1
            continue
        if line.startswith("|"):
            columns = _row(line)
            rows = []
            i += 2  # the header's separator row
            while i < end and lines[i].startswith("|"):
                rows.append(_row(lines[i]))
                i += 1
            out[section]["blocks"].append({"caption": caption, "columns": columns, "rows": rows})
            caption = ""
            continue
        ik = _IK_LIST.match(line)
        if ik:
            columns = ["method"] + [c.strip() for c in ik.group(2).split(",")]
            rows = []
            i += 1
            while i < end and lines[i].startswith("- "):
                name, values = lines[i][2:].split(":", 1)
                rows.append([name.strip()] + [v.strip() for v in values.split(",")])
                i += 1
            out[section]["blocks"].append({"caption": f"IK post-processing alone [{ik.group(1)}]",
                                           "columns": columns, "rows": rows})
            continue
        if section == "6.6" and "FMD" in line:
            rows = [[name.strip(), fmd, sa] for name, fmd, sa in
                    re.findall(r"([A-Za-z][A-Za-z ]*?):\s*FMD (\d+(?:\.\d+)?),\s*SA (\d+(?:\.\d+)?)", line)]
            if rows:
                out[section]["blocks"].append({"caption": "", "columns": ["method", "FMD", "SA"], "rows": rows})
        elif line.strip():
            caption = line.strip().rstrip(":") if line.rstrip().endswith(":") else caption
        i += 1
    return out


def cell_value(cell: str) -> dict | None:
    """A printed cell as numbers: ``{"value", "starred", "with_ik"}`` (``"0.791 (0.839)"``: the value and, in
    brackets, the one with IK post-processing; ``*``: the paper's mark for a figure computed differently), or
    None for a cell that holds no number (``–``, ``N/A``, a name)."""
    m = _NUMBER.match(cell.strip())
    if not m:
        return None
    return {"value": float(m.group(1)), "starred": bool(m.group(2)),
            "with_ik": float(m.group(3)) if m.group(3) else None}


def load() -> dict:
    """The bundled tables (``jaxcontact/data/paper_tables.json``): ``{"source", "sections"}``."""
    return json.loads(resources.files("jaxcontact").joinpath("data/paper_tables.json").read_text())
