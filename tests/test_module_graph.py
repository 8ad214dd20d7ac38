"""The package's stages import only earlier stages: read from the source's import statements (function-level
ones included) with ``ast``, no module imported."""

import ast

from helpers import ROOT

# the pipeline's order: each stage may import the ones before it, none after
STAGES = ["core", "io", "representation", "datasets", "metrics", "nn", "training", "fdelta", "manifold", "control",
          "transfer", "classifier", "evaluation", "torch", "render", "pipeline", "demo", "cli", "__init__", "__main__"]


def stage_of(path):
    rel = path.relative_to(ROOT / "jaxcontact")
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def imported_stages(path, text=None):
    """``(stage, line)`` of every jaxcontact stage the file at ``path`` imports (its text, or ``text``)."""
    package = path.relative_to(ROOT).with_suffix("").parts[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text() if text is None else text)):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = list(package[: len(package) - node.level + 1]) if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            names = [module] if node.module else [f"{module}.{a.name}" for a in node.names]
            if node.module and module == "jaxcontact":
                names = [f"jaxcontact.{a.name}" for a in node.names]
        else:
            continue
        for n in names:
            parts = n.split(".")
            if parts[0] == "jaxcontact" and len(parts) > 1:
                out.append((parts[1], node.lineno))
    return out


def test_no_stage_imports_a_later_one():
    upward = []
    for path in sorted((ROOT / "jaxcontact").rglob("*.py")):
        src = stage_of(path)
        for dst, line in imported_stages(path):
            if dst != src and dst in STAGES and STAGES.index(dst) > STAGES.index(src):
                upward.append(f"{path.relative_to(ROOT)}:{line}: {src} imports {dst}")
    assert not upward, "\n".join(upward)


def test_the_scan_sees_relative_and_function_level_imports():
    """The reader itself, on made-up module text placed in jaxcontact/transfer/: a relative import two levels
    up, one inside a function, one within the stage and absolute ones."""
    text = ("from ..classifier import model\nfrom .api import transfer\nimport jaxcontact.io.bvh\n"
            "from jaxcontact import render\n\ndef f():\n    from ..evaluation.transfer import draw_pairs\n")
    got = imported_stages(ROOT / "jaxcontact" / "transfer" / "probe.py", text)
    assert got == [("classifier", 1), ("transfer", 2), ("io", 3), ("render", 4), ("evaluation", 7)]
