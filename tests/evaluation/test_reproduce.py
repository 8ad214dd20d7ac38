"""The paper's tables as data, and `reproduce --from-results`: the paper's cells read as printed, ours read
from the result files (hand-written ones here, the committed ones for the real tables), a row without a run
holding no number."""

import json

import pytest
from helpers import MOCAP, ROOT

from jaxcontact.cli import main
from jaxcontact.evaluation import paper, reproduce

SPEC = """# spec
## 5. Metrics
| a | b |
|---|---|
| 1 | 2 |
## 6. Reference numbers (all tables)
### 6.1 f_δ accuracy [SUPP Tab. 1]
| dataset | Precision | Recall | Precision (scaled h, factor ∈ [0.5,1.5]) | Recall (scaled) |
|---|---|---|---|---|
| STYLE100 | 0.8229 | 0.8754 | 0.7676 | 0.8455 |
### 6.3 Manifolds [SUPP Tab. 3] (columns: Ct P., Ct R.)
CMU:
| method | Ct P. | Ct R. |
|---|---|---|
| MLD (pos) | 0.4232* | 0.5717* |
STYLE100:
| method | Ct P. | Ct R. |
|---|---|---|
| Ours (vel) | 0.8782 | 0.8712 |
### 6.6 Foot-velocity-constraint ablation [SUPP Tab. 2]
Constrain foot velocity: FMD 1222, SA 0.185. Ours: FMD 72, SA 0.943.
### 6.7 Comparison [SUPP Tab. 5; MAIN Tab. 3 is the 1.0 subset]
| exp (factor) | method | FMD | SA |
|---|---|---|---|
| Style 1.0 | MP | 87 (167) | 0.920 (0.760) |
IK post-processing alone [MAIN Tab. 4] (FMD, SA):
- MP: 167, 0.760
### 6.9 Inconsistencies in the source numbers (do not chase exact matches)
| x | y |
|---|---|
| 9 | 9 |
## 7. Open questions
"""


def test_parse_spec_reads_every_table_of_section_6_as_printed():
    s = paper.parse_spec(SPEC)
    assert list(s) == ["6.1", "6.3", "6.6", "6.7"]  # §5's table and §6.9's are not the paper's results
    assert s["6.1"]["ref"] == "SUPP Tab. 1" and s["6.1"]["blocks"][0]["rows"] == [
        ["STYLE100", "0.8229", "0.8754", "0.7676", "0.8455"]]
    assert [b["caption"] for b in s["6.3"]["blocks"]] == ["CMU", "STYLE100"]
    assert s["6.3"]["note"] == "columns: Ct P., Ct R." and s["6.3"]["blocks"][0]["rows"] == [["MLD (pos)", "0.4232*", "0.5717*"]]
    assert s["6.6"]["blocks"][0]["rows"] == [["Constrain foot velocity", "1222", "0.185"], ["Ours", "72", "0.943"]]
    ik = s["6.7"]["blocks"][1]
    assert ik["caption"] == "IK post-processing alone [MAIN Tab. 4]" and ik["columns"] == ["method", "FMD", "SA"]
    assert ik["rows"] == [["MP", "167", "0.760"]]
    assert s["6.7"]["blocks"][0]["rows"] == [["Style 1.0", "MP", "87 (167)", "0.920 (0.760)"]]


@pytest.mark.parametrize("cell, want", [("0.8229", (0.8229, False, None)), ("0.4232*", (0.4232, True, None)),
                                        ("87 (167)", (87.0, False, 167.0)), ("0.9100 (sic)", (0.91, False, None)),
                                        ("–", None), ("N/A", None), ("MLD", None)])
def test_cell_value(cell, want):
    got = paper.cell_value(cell)
    assert (got if got is None else (got["value"], got["starred"], got["with_ik"])) == want


def test_bundled_tables_are_what_the_spec_gives(mocap):
    spec = MOCAP.parent / "paper" / "spec.md"
    assert paper.load()["sections"] == paper.parse_spec(spec.read_text())


def _write(root, rel, obj):
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj))


def test_our_rows_come_from_the_result_files_and_a_missing_run_says_so(tmp_path):
    """A results folder with one f_δ run and one transfer evaluation (numbers made up): their rows carry
    exactly those numbers; every other row of ours says it has no run and holds no number."""
    _write(tmp_path, "fdelta/paper-bandai/result.json",
           {"held_out": {"precision": 0.5, "recall": 0.25, "scaled_precision": 0.125, "scaled_recall": 0.0625}})
    cell = {"xz_cm": 3.5, "angle_rad": 0.01, "sa": 0.75, "fmd": 100.0, "contact_precision": 0.6,
            "contact_recall": 0.7, "foot_skating": 0.2, "foot_skating_data": 0.1}
    exp = {"0.5": cell, "1.0": dict(cell, sa=0.875, xz_cm=float("nan"))}
    _write(tmp_path, f"{reproduce.BUNDLED_TRANSFER}/eval_test_k0.json",
           {"drift_gain": 0.0, "style": exp, "contact": exp, "trajectory": exp, "zswap": cell})
    cap = {"xz_cm": 1.5, "angle_rad": 0.02, "contact_precision": 0.625, "contact_recall": 0.75, "foot_skating": 0.3}
    _write(tmp_path, reproduce.CAPABILITY_PAPER_RULES,
           {"rows": {"hip scaling 0.5": cap, "data": {"foot_skating": 0.2}}, "rules": {"drift_gain": 0.0}})
    tables = {t.id: t for t in reproduce.build_tables(tmp_path)}
    ours5 = [r for r in tables["main-5"].rows if r.kind != "paper"]
    assert [(r.kind, r.label) for r in ours5] == [("ours, paper's rules", "hip scaling 0.5 (raw test walks)"),
                                                   ("ours, bundled", "hip scaling, hip replacing, projection")]
    assert ours5[0].values == {**{c: None for c in ours5[0].values}, **cap} and ours5[0].data_fv == 0.2
    assert ours5[0].departures == "the bundled manifold" and ours5[1].missing.startswith("no run")
    fd = {r.kind: r for r in tables["supp-1"].rows if r.kind != "paper"}
    assert fd["ours, bundled"].values == {"precision": 0.5, "recall": 0.25, "scaled_precision": 0.125,
                                          "scaled_recall": 0.0625}
    assert fd["ours, study"].missing.startswith("no run") and set(fd["ours, study"].values.values()) == {None}
    rules = [r for r in tables["supp-5"].rows if r.kind == "ours, paper's rules"]
    assert [r.label for r in rules] == [f"{e} {f}, ours" for e in ("Style", "Contact", "Traj") for f in ("0.5", "1.0")]
    assert rules[1].values["sa"] == 0.875 and rules[1].values["xz_cm"] is None  # NaN in a file is no number
    assert "drift gain k = 0" in rules[0].departures and rules[0].data_fv == 0.1
    bundled = [r for r in tables["supp-5"].rows if r.kind.startswith("ours, bundled") or "option" in r.kind]
    assert len(bundled) == 16 and all(r.missing and set(r.values.values()) == {None} for r in bundled)
    reproduce.write_tables(list(tables.values()), tmp_path)
    js = json.loads((tmp_path / "tables.json").read_text())  # strict: no NaN
    assert [t["ref"] for t in js["tables"]] == ["Main Tab. 1", "Main Tab. 2", "Main Tab. 3", "Main Tab. 4",
                                                "Main Tab. 5", "Supp. Tab. 1", "Supp. Tab. 2", "Supp. Tab. 3",
                                                "Supp. Tab. 4", "Supp. Tab. 5"]
    md = (tmp_path / "tables.md").read_text()
    assert "| ours, bundled | f_δ `paper-bandai`, Bandai-Namco held-out takes | 0.500 | 0.250 | 0.125 | 0.0625 |" in md


def test_reproduce_from_results_writes_the_papers_numbers_and_ours(tmp_path, capsys):
    """The committed results: the paper's headline numbers are there, and the bundled rows hold the numbers
    of their result files."""
    assert main(["reproduce", "--from-results", "-o", str(tmp_path / "t")]) == 0
    md = (tmp_path / "t" / "tables.md").read_text()
    for paper_cells in ("| 0.823 | 0.875 |", "| 0.878 | 0.871 |", "| 0.943 |", "| 0.741 | 0.784 |",
                        "| Constrain foot velocity | 1222 | 0.185 |"):
        assert paper_cells in md
    js = json.loads((tmp_path / "t" / "tables.json").read_text())
    res = ROOT / "experiments" / "results"
    ev = json.loads((res / reproduce.BUNDLED_EVAL).read_text())
    t5 = next(t for t in js["tables"] if t["id"] == "supp-5")
    row = next(r for r in t5["rows"] if r["kind"] == "ours, bundled" and r["label"] == "Contact 1.0, ours")
    assert row["values"]["contact_precision"] == ev["contact"]["1.0"]["contact_precision"]
    assert row["values"]["sa"] == ev["contact"]["1.0"]["sa"] and "contact dial timing" in row["departures"]
    k0 = json.loads((res / reproduce.BUNDLED_TRANSFER / "eval_test_k0.json").read_text())
    row = next(r for r in t5["rows"] if r["kind"] == "ours, paper's rules" and r["label"] == "Style 1.0, ours")
    assert row["values"]["sa"] == k0["style"]["1.0"]["sa"] and "k = 0;" in row["departures"]
    assert any(r["kind"] == "ours, ablation" and r["missing"] for t in js["tables"] if t["id"] == "supp-2"
               for r in t["rows"])
    assert "Supp. Tab. 2" in capsys.readouterr().out


def test_reproduce_refuses_what_it_cannot_do(tmp_path, capsys):
    assert main(["reproduce", "--data", str(tmp_path / "none"), "-o", str(tmp_path / "t")]) == 2
    assert "--data: no such folder" in capsys.readouterr().err and not (tmp_path / "t").exists()
    assert main(["reproduce", "--pairs", "0", "-o", str(tmp_path / "t")]) == 2
    assert "--pairs and --samples must be at least 1" in capsys.readouterr().err and not (tmp_path / "t").exists()
    (tmp_path / "f").write_text("")
    assert main(["reproduce", "--from-results", "-o", str(tmp_path / "f")]) == 2
    assert main(["reproduce", "--from-results", "-o", str(tmp_path / "no" / "t")]) == 2
    assert main(["reproduce", "--from-results", "--results", str(tmp_path / "none"), "-o", str(tmp_path / "t")]) == 2
    assert "no results folder" in capsys.readouterr().err
    for bad, why in ((["--train", "--from-results"], "it takes neither --from-results nor --data"),
                     (["--train", "--data", str(tmp_path)], "it takes neither"),
                     (["--config", "paper"], "--config applies to --train")):
        assert main(["reproduce", *bad, "-o", str(tmp_path / "t")]) == 2
        assert why in capsys.readouterr().err and not (tmp_path / "t").exists()


def test_the_retraining_writes_only_into_its_own_folder(tmp_path):
    """``reproduce --train`` runs the retraining recipe with ``--out``: every workdir, result file and model
    its commands name lies in that folder, the generator is trained through the re-trained manifold and f_δ, and
    the paper-size recipe trains the ``paper`` configurations."""
    import subprocess
    import sys

    script = reproduce.train_script()
    for config in ("cpu", "paper"):
        out = subprocess.run([sys.executable, str(script), "--dry-run", "--out", str(tmp_path), "--config", config],
                             capture_output=True, text=True, cwd=ROOT, check=True).stdout.splitlines()
        paths = [a for line in out for a in line.split() if a.startswith("/") and "python" not in a]
        written = [p for p in paths if "/mocap/" not in p]
        assert written and all(p.startswith(str(tmp_path)) for p in written), written
        models = str(tmp_path / "models")
        train = [line for line in out if " train-transfer " in line]
        assert train and all(f"--manifold {models}/manifold_bandai.msgpack --contact-net {models}/fdelta_bandai.msgpack"
                             in line for line in train)
        assert sum(f"--config {config} " in line for line in out) == (2 if config == "paper" else 1)
        assert any(line.endswith(f"--models {models}") for line in out)
