"""The paper's tables rebuilt from the committed result files, ours beside the paper's.

:func:`build_tables` reads ``experiments/results/`` (each run's folder, as the experiment scripts wrote it)
and the paper's numbers (:func:`jaxcontact.evaluation.paper.load`), and gives every table of the paper's main
text and supplement with three kinds of row side by side: the paper's own, ours at the paper's rules and ours
as bundled, each departure named in its row, plus the ablations and baselines that have a run. A row whose
run does not exist says so (``missing``) and holds no number; :func:`write_tables` writes the tables as
Markdown and JSON.

:func:`rerun_evaluations` re-runs, from the bundled models, the evaluations behind the bundled rows and the
rows at the paper's rules (f_δ; the manifold at k = 0 and at its own k; the generator by its file's rules, the
paper's, with feet locked on f_δ's contacts, with its earlier dials and with the gait style dial), each
writing the file the committed one is (same name, same keys); :func:`build_tables` given both folders takes
those rows from the re-run files and says so in each row's source, the rest from the committed results.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from . import paper as paper_tables

__all__ = ["Row", "Table", "RERUN", "MODEL_FILES", "build_tables", "rerun_evaluations", "compare_results", "write_tables",
           "to_markdown", "default_results", "load_models", "train_script"]

# the paper's column headers → our result files' keys
PAPER_KEYS = {"Precision": "precision", "Recall": "recall", "Precision (scaled h, factor ∈ [0.5,1.5])": "scaled_precision",
              "Recall (scaled)": "scaled_recall", "Ct P.": "contact_precision", "Ct R.": "contact_recall",
              "CtP": "contact_precision", "CtR": "contact_recall", "FMD_vel": "fmd_vel", "Fv": "foot_skating",
              "Percep.": "perceptual", "Rec": "reconstruction", "XZ": "xz_cm", "Ang": "angle_rad", "SA": "sa"}
HEADERS = {"precision": "P", "recall": "R", "scaled_precision": "P, hip scaled", "scaled_recall": "R, hip scaled",
           "contact_precision": "Ct P.", "contact_recall": "Ct R.", "fmd_vel": "FMD_vel", "fmd": "FMD",
           "foot_skating": "Fv", "perceptual": "Percep.", "reconstruction": "Rec", "xz_cm": "XZ (cm)",
           "angle_rad": "Ang", "sa": "SA"}
TRANSFER_COLUMNS = ("xz_cm", "angle_rad", "fmd", "sa", "contact_precision", "contact_recall", "foot_skating")
MANIFOLD_COLUMNS = ("contact_precision", "contact_recall", "fmd_vel", "foot_skating", "reconstruction")
BUNDLED_TRANSFER = "transfer/cpu-residual-scratch4-then-style5-style300-2"
BUNDLED_TRANSFER_DEPARTURES = ("cpu configuration; residual hip head; L_style weighted 100, then 300; "
                               "path loss in decimetres")
# the bundled generator's evaluations: by the rules its file carries (the "anchored" trajectory dial since
# 2026-12-24), by those it carried before ("path"), and with the "gait" style dial (an option, not the default)
BUNDLED_EVAL = f"{BUNDLED_TRANSFER}/eval_test_k0.1_tj-anchored_ct-timing.json"
EARLIER_EVAL = f"{BUNDLED_TRANSFER}/eval_test_k0.1_tj-path_ct-timing.json"
GAIT_EVAL = f"{BUNDLED_TRANSFER}/eval_test_k0.1_tj-anchored_ct-timing_st-gait.json"


@dataclasses.dataclass
class Row:
    """One row: ``kind`` is ``"paper"`` or ``"ours, …"``; ``values`` by column key (None: not measured);
    ``data_fv`` the data's own foot skating where Fv is shown (ours are in our units, the paper's in its);
    ``source`` the result file (relative to the results folder) or the paper's table; ``missing`` why a row
    has no numbers."""

    kind: str
    label: str
    values: dict
    source: str
    departures: str = ""
    data_fv: float | None = None
    missing: str | None = None
    starred: tuple = ()


@dataclasses.dataclass
class Table:
    id: str
    ref: str
    title: str
    columns: tuple
    rows: list
    notes: list


MODEL_FILES = {"fdelta": "fdelta_bandai.msgpack", "manifold": "manifold_bandai.msgpack",
               "transfer": "transfer_bandai.msgpack", "classifier": "style_classifier_bandai.msgpack"}


def load_models(folder: Path | str | None = None) -> dict:
    """The four models :func:`rerun_evaluations` runs, from ``folder`` (the files a retraining exported, named
    as the package's: :data:`MODEL_FILES`; None: the bundled ones)."""
    from .. import classifier, fdelta, manifold, transfer

    loaders = {"fdelta": fdelta.load, "manifold": manifold.load, "transfer": transfer.load, "classifier": classifier.load}
    if folder is None:
        return {k: load() for k, load in loaders.items()}
    missing = [n for n in MODEL_FILES.values() if not (Path(folder) / n).is_file()]
    if missing:
        raise FileNotFoundError(f"{folder}: no {', '.join(missing)} (a retraining exports all four)")
    return {k: load(Path(folder) / MODEL_FILES[k]) for k, load in loaders.items()}


def train_script() -> Path | None:
    """``experiments/train_defaults.py`` of the source checkout this package is imported from, if it is one."""
    path = Path(__file__).resolve().parents[2] / "experiments" / "train_defaults.py"
    return path if path.is_file() else None


def default_results() -> Path | None:
    """``experiments/results`` of the source checkout this package is imported from, if it is one."""
    path = Path(__file__).resolve().parents[2] / "experiments" / "results"
    return path if path.is_dir() else None


class _Results:
    """Result files by path relative to a results folder, looked up in ``roots`` in order (a re-run folder
    first, then the committed results)."""

    def __init__(self, *roots: Path):
        self.roots = [Path(r) for r in roots if r is not None]

    def get(self, rel: str):
        for root in self.roots:
            path = root / rel
            if path.is_file():
                return json.loads(path.read_text())
        return None


# the files rerun_evaluations writes, by what it re-runs: f_δ's held-out numbers; the manifold at the paper's
# k = 0 (``held_out``) and at its own (``test``); the generator by its file's rules, the paper's, with feet locked
# on f_δ's contacts at k = 0.1, with the dials it carried before (trajectory "path") and with the gait style dial
CAPABILITY, CAPABILITY_PAPER_RULES = "control/table5/result.json", "control/table5-paper-rules/result.json"
RERUN = {
    "fdelta": ("fdelta/paper-bandai/result.json",),
    "manifold": ("manifold/sequence-cpu/result.json", "manifold/sequence-cpu/selection.json"),
    "transfer": (BUNDLED_EVAL, f"{BUNDLED_TRANSFER}/eval_test_k0.json",
                 f"{BUNDLED_TRANSFER}/eval_test_k0.1_locked-fdelta.json", EARLIER_EVAL, GAIT_EVAL),
    "capability": (CAPABILITY, CAPABILITY_PAPER_RULES),
}


def _finite(x):
    return float(x) if isinstance(x, (int, float)) and math.isfinite(x) else None


def _pick(d: dict | None, columns, rename: dict | None = None) -> dict:
    rename = rename or {}
    return {c: _finite((d or {}).get(rename.get(c, c))) for c in columns}


def _paper_rows(section: dict, columns, block: int = 0, label_cols: int = 1, prefix: str = "") -> list[Row]:
    """The paper's rows of one block of a section (the plain values; a bracketed one, with IK
    post-processing, is left to the IK table's own block); ``label_cols`` leading cells name the row."""
    b = section["blocks"][block]
    ref = section["ref"].split(";")[0]
    if "[" in b["caption"]:  # a block with its own reference (the IK rows: MAIN Tab. 4)
        ref = b["caption"].split("[")[1].rstrip("]")
    keys = [PAPER_KEYS.get(c, c) for c in b["columns"]]
    if "fmd_vel" in columns:
        keys = ["fmd_vel" if k == "FMD" else k for k in keys]
    keys = ["fmd" if k == "FMD" else k for k in keys]
    out = []
    for cells in b["rows"]:
        label = prefix + ", ".join(cells[:label_cols])
        values, starred = {}, []
        for k, cell in zip(keys[label_cols:], cells[label_cols:]):
            v = paper_tables.cell_value(cell)
            values[k] = v["value"] if v else None
            if v and v["starred"] and k in columns:
                starred.append(k)
        out.append(Row("paper", label, {c: values.get(c) for c in columns}, f"paper, {ref}",
                       starred=tuple(starred)))
    return out


def _missing(kind: str, label: str, columns, why: str, departures: str = "") -> Row:
    return Row(kind, label, {c: None for c in columns}, "", departures, missing=why)


def _fdelta(R: _Results, P: dict) -> Table:
    cols = ("precision", "recall", "scaled_precision", "scaled_recall")
    rows = _paper_rows(P["6.1"], cols)
    for run, kind, dep in (("paper-bandai", "ours, bundled", "contact labels ε_v 1 cm², ε_H 5 cm above rest"),
                           ("gait-labels", "ours, study", "contact labels ε_v 12 cm², ε_H 3 cm above rest (gait-checked)")):
        rel = f"fdelta/{run}/result.json"
        d = R.get(rel)
        if d is None:
            rows.append(_missing(kind, f"f_δ, {run}", cols, f"no run ({rel} absent)", dep))
        else:
            rows.append(Row(kind, f"f_δ `{run}`, Bandai-Namco held-out takes", _pick(d["held_out"], cols), rel, dep))
    rows.append(_missing("ours, paper's rules", "f_δ on labels at the paper's thresholds (ε_v 0.02, ε_H 10 cm)",
                         cols, "no run: f_δ was not trained on labels at the paper's literal thresholds (in "
                         "centimetres they label a third of a Bandai walk stance and a quarter flight, "
                         "docs/gait_shares.md)"))
    return Table("supp-1", "Supp. Tab. 1", "f_δ: contacts from the hip velocity", cols, rows,
                 ["The paper's rows are STYLE100 and CMU; ours are Bandai-Namco 1 + 2 (split by take)."])


def _manifold_rows(R: _Results, cols) -> list[Row]:
    rows = []
    names = {"sequence-cpu": ("the bundled manifold (sequence level)", "ours, bundled"),
             "frame-cpu": ("frame-level variant (ablation)", "ours, ablation"),
             "nohip-cpu": ("no hip condition, MLD-like (ablation)", "ours, ablation")}
    for run, (label, kind) in names.items():
        res, sel = R.get(f"manifold/{run}/result.json"), R.get(f"manifold/{run}/selection.json")
        if res is None:
            rows.append(_missing("ours, paper's rules", label, cols, f"no run (manifold/{run} absent)"))
            continue
        h = res["held_out"]
        vals = _pick(h, cols, {"reconstruction": "reconstruction_cm"})
        rows.append(Row("ours, paper's rules" if kind == "ours, bundled" else kind,
                        f"{label}, k = 0, velocity", vals, f"manifold/{run}/result.json", "cpu configuration",
                        _finite(h.get("foot_skating_data"))))
        if sel and sel.get("test"):
            t = sel["test"]
            rows.append(Row(kind, f"{label}, velocity, gain chosen on validation takes",
                            _pick(t, cols, {"reconstruction": "reconstruction_cm"}),
                            f"manifold/{run}/selection.json", f"cpu configuration; {_rules_of(t)}",
                            _finite(t.get("foot_skating_data"))))
    return rows


def _main1(R, P) -> Table:
    cols = ("contact_precision", "contact_recall", "fmd_vel", "foot_skating", "perceptual")
    rows = _paper_rows(P["6.2"], cols) + _manifold_rows(R, cols)
    return Table("main-1", "Main Tab. 1", "The motion manifold against its ablations", cols, rows,
                 ["The paper's numbers are on STYLE100 (its data's Fv 0.68); ours on Bandai-Namco test takes, "
                  "prior samples along each test hip, Fv with the data's own beside it. Our FMD_vel is on our "
                  "feature scale, not comparable to the paper's. No perceptual study was run."])


def _supp3(R, P) -> Table:
    cols = MANIFOLD_COLUMNS
    rows = (_paper_rows(P["6.3"], cols, 0, prefix="CMU, ") + _paper_rows(P["6.3"], cols, 1, prefix="STYLE100, ")
            + _manifold_rows(R, cols))
    rows.append(_missing("ours, paper's rules", "rotation and position reconstruction modes", cols,
                         "no run: the manifold study evaluated the velocity mode only"))
    return Table("supp-3", "Supp. Tab. 3", "Manifolds by reconstruction mode", cols, rows,
                 ["Rec is the reconstruction error (ours in cm)."])


def _transfer_row(d: dict | None, rel: str, exp: str, factor: str, kind: str, label: str, deps: str) -> Row:
    cols = TRANSFER_COLUMNS
    if d is None:
        return _missing(kind, label, cols, f"no run ({rel} absent)", deps)
    r = d[exp][factor]
    return Row(kind, label, _pick(r, cols), rel, deps, _finite(r.get("foot_skating_data")))


def _rules_of(d: dict | None) -> str:
    from ..core.rules import InferenceRules

    return "" if d is None else InferenceRules.from_record(d).describe()


def _supp5(R, P, factors=("0.5", "1.0")) -> Table:
    cols = TRANSFER_COLUMNS
    paper = _paper_rows(P["6.7"], cols, 0, label_cols=2)
    k0_rel, b_rel = f"{BUNDLED_TRANSFER}/eval_test_k0.json", BUNDLED_EVAL
    k0, b, e, g = R.get(k0_rel), R.get(b_rel), R.get(EARLIER_EVAL), R.get(GAIT_EVAL)
    names = {"style": "Style", "contact": "Contact", "trajectory": "Traj"}
    rows = []
    for exp, name in names.items():
        for factor in factors:
            rows += [r for r in paper if r.label.startswith(f"{name} {factor},")]
            rows.append(_transfer_row(k0, k0_rel, exp, factor, "ours, paper's rules", f"{name} {factor}, ours",
                                      f"{BUNDLED_TRANSFER_DEPARTURES} (training); {_rules_of(k0)}"))
            rows.append(_transfer_row(b, b_rel, exp, factor, "ours, bundled", f"{name} {factor}, ours",
                                      f"{BUNDLED_TRANSFER_DEPARTURES}; {_rules_of(b)}"))
            rows.append(_transfer_row(e, EARLIER_EVAL, exp, factor, "ours, bundled until 2026-12-24",
                                      f"{name} {factor}, ours", f"{BUNDLED_TRANSFER_DEPARTURES}; {_rules_of(e)}"))
            if exp != "contact":  # the style dial moves nothing at style weight 0
                rows.append(_transfer_row(g, GAIT_EVAL, exp, factor, "ours, style gait dial (an option)",
                                          f"{name} {factor}, ours", f"{BUNDLED_TRANSFER_DEPARTURES}; {_rules_of(g)}"))
            if exp == "style" and factor == "1.0" and b is not None:
                z = b["zswap"]
                rows.append(Row("ours, baseline", "Style 1.0, z-swap (the content's hip, the style's latent)",
                                _pick(z, cols), b_rel, f"the bundled manifold; {_rules_of(b)}",
                                _finite(z.get("foot_skating_data"))))
    ident = ("supp-5", "Supp. Tab. 5") if len(factors) == 2 else ("main-3", "Main Tab. 3")
    return Table(*ident, "Style transfer against prior methods: the style, contact and trajectory experiments",
                 cols, rows, ["The paper's data has Fv 0.64; ours is Bandai-Namco, 256 test pairs, with its Fv "
                              "beside ours. The paper's contact P/R is against the contact motion in the contact "
                              "experiment and against the content otherwise; ours the same. FMD is the style FMD "
                              "on our classifier's embedding, not comparable to the paper's in scale. Our XZ in the "
                              "trajectory experiment at 0.5 is not defined (no single reference path)."])


def _main2(R, P) -> Table:
    cols = TRANSFER_COLUMNS
    rows = _paper_rows(P["6.4"], cols, 0, label_cols=2)
    rows.append(_missing("ours, paper's rules", "the generator without L_style, through each manifold", cols,
                         "no run: every generator here was trained with L_style"))
    return Table("main-2", "Main Tab. 2", "The manifold inside the framework, without L_style", cols, rows, [])


def _supp4(R, P) -> Table:
    cols = TRANSFER_COLUMNS
    rows = _paper_rows(P["6.5"], cols, 0, prefix="+ style loss, ")
    rows.append(_missing("ours, paper's rules", "− style loss", cols,
                         "no run: every generator here was trained with L_style"))
    rel = "transfer/cpu/eval_test.json"
    d = R.get(rel)
    rows.append(_transfer_row(d, rel, "style", "1.0", "ours, ablation",
                              "+ style loss at the paper's weight 1 (the paper's hip head), style 1.0",
                              f"cpu configuration; path loss in decimetres; {_rules_of(d)}"))
    b_rel = BUNDLED_EVAL
    b = R.get(b_rel)
    rows.append(_transfer_row(b, b_rel, "style", "1.0", "ours, bundled", "+ style loss, bundled, style 1.0",
                              f"{BUNDLED_TRANSFER_DEPARTURES}; {_rules_of(b)}"))
    return Table("supp-4", "Supp. Tab. 4", "The effect of L_style (the style experiment)", cols, rows, [])


def _supp2(R, P) -> Table:
    cols = ("fmd", "sa")
    rows = _paper_rows(P["6.6"], cols)
    rows.append(_missing("ours, ablation", "a generator trained with a foot-velocity constraint", cols,
                         "no run: the ablation has not been trained here"))
    return Table("supp-2", "Supp. Tab. 2", "The foot-velocity-constraint ablation", cols, rows, [])


def _main4(R, P) -> Table:
    cols = ("fmd", "sa", "contact_precision", "contact_recall", "foot_skating")
    rows = _paper_rows(P["6.7"], cols, 1)
    rows = [dataclasses.replace(r, label=r.label + " + IK") for r in rows]
    rows += [r for r in _paper_rows(P["6.7"], cols, 0, label_cols=2) if r.label.startswith("Style 1.0, Ours")]
    for rel, label, kind in ((BUNDLED_EVAL, "bundled, style 1.0", "ours, bundled"),
                             (f"{BUNDLED_TRANSFER}/eval_test_k0.1_locked-fdelta.json",
                              "bundled, style 1.0, feet locked by IK on f_δ's contacts", "ours, bundled + IK")):
        d = R.get(rel)
        row = _transfer_row(d, rel, "style", "1.0", kind, label, f"{BUNDLED_TRANSFER_DEPARTURES}; {_rules_of(d)}")
        rows.append(dataclasses.replace(row, values={c: row.values.get(c) for c in cols}))
    return Table("main-4", "Main Tab. 4", "IK post-processing", cols, rows,
                 ["The paper applies IK to its baselines (its own method has none); ours shows what the same "
                  "post-process does to the bundled generator's outputs."])


def _main5(R, P) -> Table:
    from ..core.rules import InferenceRules

    cols = TRANSFER_COLUMNS
    rows = _paper_rows(P["6.8"], cols)
    for kind, rel in (("ours, paper's rules", CAPABILITY_PAPER_RULES), ("ours, bundled", CAPABILITY)):
        d = R.get(rel)
        if d is None:
            rows.append(_missing(kind, "hip scaling, hip replacing, projection", cols, f"no run ({rel} absent)"))
            continue
        fv = _finite(d["rows"].get("data", {}).get("foot_skating"))
        deps = InferenceRules.from_record(d["rules"]).departures()  # the rules it ran by, as it records them
        for name in ("hip scaling 0.5", "hip scaling 1.5", "hip replacing", "projection of raw clips"):
            if name in d["rows"]:
                rows.append(Row(kind, f"{name} (raw test walks)", _pick(d["rows"][name], cols), rel,
                                "; ".join(["the bundled manifold", *deps]), fv))
    return Table("main-5", "Main Tab. 5", "The manifold's capability: hip scaling, hip replacing, projection",
                 cols, rows, ["The paper applies these to its style-transfer outputs and to the baselines'; ours to "
                              "25 raw held-out walks (no FMD or SA: no style to judge)."])


def build_tables(results: Path | str | None = None, rerun: Path | str | None = None) -> list[Table]:
    """Every table of the paper (main Tabs. 1–5, supplement Tabs. 1–5), ours beside the paper's, read from
    ``results`` (default: :func:`default_results`), and with ``rerun`` (a folder :func:`rerun_evaluations` wrote)
    the rows it re-ran from there, their source marked ``re-run``. Raises ``FileNotFoundError`` when there is no
    results folder."""
    root = Path(results) if results is not None else default_results()
    if root is None or not root.is_dir():
        raise FileNotFoundError(f"results folder not found: {root or 'experiments/results of a source checkout'}"
                                " (give --results DIR)")
    R, P = _Results(rerun, root), paper_tables.load()["sections"]
    tables = [_main1(R, P), _main2(R, P), _supp5(R, P, ("1.0",)), _main4(R, P), _main5(R, P),
              _fdelta(R, P), _supp2(R, P), _supp3(R, P), _supp4(R, P), _supp5(R, P)]
    if rerun is not None:
        fresh = {str(p.relative_to(rerun)) for p in Path(rerun).rglob("*.json")}
        for t in tables:
            t.rows = [dataclasses.replace(r, source=f"re-run: {r.source}") if r.source in fresh else r for r in t.rows]
    return tables


def _jobs(split: str, pairs: int, samples: int, max_windows: int | None):
    """``(name, result file, evaluation)`` of each re-run; an evaluation takes (models, dataset) and returns
    the file's content."""
    from ..core.rules import InferenceRules
    from ..fdelta import clip_arrays, evaluate_contact
    from ..manifold import evaluate_manifold
    from .transfer import evaluate_transfer

    def manifold(rules):
        return lambda M, ds: evaluate_manifold(M["manifold"], ds, split=split, samples=samples, rules=rules(M["manifold"]),
                                               max_windows=max_windows)

    def capability(rules):
        def run(M, ds):
            from .capability import capability_clips, evaluate_capability

            m = M["manifold"]
            return evaluate_capability(m, capability_clips(ds, m.profile, split), rules=rules(m.rules))
        return run

    def generator(rules, lock=None):
        def run(M, ds):
            model = M["transfer"].with_rules(rules(M["transfer"].rules))
            return evaluate_transfer(model, M["classifier"], ds, split=split, pairs=pairs, lock=lock)
        return run

    f, m, t, c = RERUN["fdelta"], RERUN["manifold"], RERUN["transfer"], RERUN["capability"]
    return [
        ("fdelta", f[0], lambda M, ds: {"held_out": evaluate_contact(M["fdelta"], clip_arrays(ds, split))}),
        ("manifold", m[0], lambda M, ds: {"held_out": manifold(lambda _: InferenceRules.paper())(M, ds)}),
        ("manifold", m[1], lambda M, ds: {"test": manifold(lambda mm: mm.rules)(M, ds)}),
        ("transfer", t[0], generator(lambda r: r)),
        ("transfer", t[1], generator(lambda r: InferenceRules.paper())),
        ("transfer", t[2], generator(lambda r: r.replace(trajectory_dial="code", contact_dial="code", style_dial="code"), lock="fdelta")),
        ("transfer", t[3], generator(lambda r: r.replace(trajectory_dial="path", style_dial="code"))),
        ("transfer", t[4], generator(lambda r: r.replace(style_dial="gait"))),
        ("capability", c[0], capability(lambda r: r)),
        ("capability", c[1], capability(lambda r: InferenceRules.paper())),
    ]


def rerun_evaluations(out: Path | str, ds, *, only=tuple(RERUN), split: str = "test", pairs: int = 256,
                      samples: int = 20, max_windows: int | None = None, models: dict | None = None,
                      progress=None) -> dict:
    """Re-run the evaluations of :data:`RERUN` (those of the models named in ``only``) with the bundled models
    (or ``models``: ``fdelta``, ``manifold``, ``transfer``, ``classifier``) on ``ds``'s ``split``, each written
    to ``out/<its file>`` as the committed file is (``pairs`` test pairs for the generator, ``samples`` prior
    samples per hip and at most ``max_windows`` windows for the manifold: the committed numbers used 256, 20
    and all). ``progress(stage, done, total)`` before and after each. Returns ``{file: seconds}``."""
    import time

    from ..io.storage import write_json_atomic

    unknown = set(only) - set(RERUN)
    if unknown:
        raise ValueError(f"only: unknown models {sorted(unknown)}; they are {sorted(RERUN)}")
    out = Path(out)
    if models is None:
        models = load_models()
    jobs = [j for j in _jobs(split, pairs, samples, max_windows) if j[0] in only]
    say = progress or (lambda stage, done, total: None)
    seconds = {}
    for i, (_, rel, run) in enumerate(jobs):
        say(rel, i, len(jobs))
        t0 = time.perf_counter()
        result = run(models, ds)
        seconds[rel] = time.perf_counter() - t0
        write_json_atomic(out / rel, {"re_run_by": "jaxcontact reproduce", "split": split, **result})
    say("done", len(jobs), len(jobs))
    return seconds


def _numbers(d, prefix=""):
    """Every finite number of a nested result, by its key path."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _numbers(v, f"{prefix}/{k}" if prefix else str(k))
    elif isinstance(d, (int, float)) and not isinstance(d, bool) and math.isfinite(d):
        yield prefix, float(d)


def compare_results(rerun: Path | str, results: Path | str) -> dict:
    """Per re-run file, the largest difference of any number it shares with the committed file (relative for
    numbers above 1), and how many it shares: what a re-run changed."""
    out = {}
    for path in sorted(Path(rerun).rglob("*.json")):
        rel = str(path.relative_to(rerun))
        committed = Path(results) / rel
        if not committed.is_file():
            out[rel] = {"shared": 0, "max_difference": None}
            continue
        a, b = dict(_numbers(json.loads(path.read_text()))), dict(_numbers(json.loads(committed.read_text())))
        shared = [k for k in a if k in b and not k.endswith("seconds")]
        diffs = [abs(a[k] - b[k]) / max(1.0, abs(b[k])) for k in shared]
        out[rel] = {"shared": len(shared), "max_difference": max(diffs) if diffs else None,
                    "worst": shared[diffs.index(max(diffs))] if diffs else None}
    return out


def _fmt(v) -> str:
    if v is None:
        return "–"
    a = abs(v)
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 1:
        return f"{v:.2f}"
    if a >= 0.1 or a == 0:
        return f"{v:.3f}"
    return f"{v:.3g}"


def to_markdown(tables: list[Table], note: str | None = None) -> str:
    out = ["# The paper's tables, ours beside them", "", *([note, ""] if note else []),
           "Rebuilt by `jaxcontact reproduce` from the result files under `experiments/results/` (rows whose "
           "source says `re-run` from evaluations it re-ran with the bundled models) and the paper's numbers (`jaxcontact/data/paper_tables.json`, from `shared/paper/spec.md` §6). "
           "Kinds: **paper** (the paper's own numbers), **ours, paper's rules** (this project's models run by the "
           "paper's inference rules), **ours, bundled** (as the package ships, each departure named), ablations "
           "and baselines. Fv: ours with the data's own in brackets. *: the paper's mark (a figure computed "
           "differently, see the paper).", ""]
    for t in tables:
        out += [f"## {t.ref}: {t.title}", ""]
        out.append("| kind | row | " + " | ".join(HEADERS.get(c, c) for c in t.columns) + " | departures | source |")
        out.append("|" + "---|" * (len(t.columns) + 4))
        for r in t.rows:
            cells = []
            for c in t.columns:
                s = _fmt(r.values.get(c))
                if c == "foot_skating" and r.data_fv and r.values.get(c) is not None:
                    s += f" (data {_fmt(r.data_fv)})"
                if c in r.starred:
                    s += "*"
                cells.append(s)
            src = r.missing if r.missing else (f"`{r.source}`" if not r.source.startswith("paper") else r.source)
            out.append(f"| {r.kind} | {r.label} | " + " | ".join(cells) + f" | {r.departures or '–'} | {src} |")
        out += [""] + [f"{n}" for n in t.notes] + ([""] if t.notes else [])
    return "\n".join(out).rstrip() + "\n"


def to_json(tables: list[Table]) -> dict:
    return {"tables": [{"id": t.id, "ref": t.ref, "title": t.title, "columns": list(t.columns), "notes": t.notes,
                        "rows": [dataclasses.asdict(r) for r in t.rows]} for t in tables]}


def write_tables(tables: list[Table], out: Path | str, note: str | None = None) -> tuple[Path, Path]:
    """``tables.md`` and ``tables.json`` in the folder ``out`` (which must exist), each written atomically;
    ``note``, a paragraph above the tables (what made the re-run rows)."""
    from ..io.storage import atomic_write

    out = Path(out)
    md, js = out / "tables.md", out / "tables.json"
    atomic_write(md, to_markdown(tables, note).encode())
    atomic_write(js, (json.dumps(to_json(tables), indent=1, ensure_ascii=False, allow_nan=False) + "\n").encode())
    return md, js
