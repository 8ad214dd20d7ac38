"""The curated API: the names scripts rely on exist, and every public function and class of the top level
and of each stage's ``__init__`` has a docstring."""

import importlib
import inspect

import pytest

import jaxcontact as jc

STAGES = ["core", "io", "representation", "datasets", "nn", "fdelta", "manifold", "training", "metrics", "control",
          "render", "cli", "transfer", "classifier", "demo", "pipeline"]


def test_names_scripts_rely_on():
    for name in ("load_fdelta", "load_manifold", "encode_motion", "load_bvh", "save_bvh", "Motion", "Skeleton",
                 "transfer_motion", "project_motion", "sample_motion", "edit_motion", "InferenceRules"):
        assert callable(getattr(jc, name)), name
    for name in ("predict", "probability", "hard_probability", "logits", "load"):
        assert callable(getattr(jc.fdelta, name)), name
    for name in ("encode", "decode", "sample", "project", "animate", "project_clip", "sample_clip", "load"):
        assert callable(getattr(jc.manifold, name)), name


@pytest.mark.parametrize("module", ["jaxcontact"] + [f"jaxcontact.{s}" for s in STAGES])
def test_every_public_name_is_documented(module):
    mod = importlib.import_module(module)
    assert mod.__doc__ and mod.__doc__.strip(), f"{module} has no docstring"
    missing = []
    for name in getattr(mod, "__all__", ()):
        obj = getattr(mod, name)
        if inspect.ismodule(obj):
            continue
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and not (obj.__doc__ or "").strip():
            missing.append(name)
    assert not missing, f"{module}: no docstring on {missing}"


def test_no_private_name_is_imported_across_modules():
    """``from x import _name`` between the package's modules (a helper in the wrong room)."""
    import pathlib
    import re

    root = pathlib.Path(jc.__file__).parent
    offenders = []
    for path in root.rglob("*.py"):
        for line in path.read_text().splitlines():
            m = re.match(r"\s*from\s+(\S+)\s+import\s+(.+)", line)
            if m and m.group(1).startswith((".", "jaxcontact")):
                names = [n.strip().split(" as ")[0] for n in m.group(2).strip("()").split(",")]
                offenders += [f"{path.relative_to(root)}: {n}" for n in names if n.startswith("_")]
    assert not offenders, offenders
