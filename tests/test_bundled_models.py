"""The bundled models reproduce numbers recorded with them, on a small held-out subset: f_δ and the
manifold those recorded before the package was reorganised (the whole test split:
``python experiments/check_bundled.py``), the style classifier and generator those recorded when they were
bundled."""

import json
from pathlib import Path

import re

import pytest

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact.fdelta import clip_arrays, evaluate_contact
from jaxcontact.manifold import evaluate_manifold

REFERENCE = json.loads((Path(__file__).parent / "data" / "bundled_subset_reference.json").read_text())


@pytest.fixture(scope="module")
def subset(mocap, tmp_path_factory):
    sources = D.discover([mocap / "bandai-namco-1", mocap / "bandai-namco-2"])
    held_out = {s.take for s, t in zip(sources, D.split_by_take(sources)) if t == 1}
    assert set(REFERENCE["takes"]) <= held_out  # they are test takes of the default split
    by_take = {s.take: s for s in sources}
    return D.build_dataset(sources=[by_take[t] for t in REFERENCE["takes"]], cache=tmp_path_factory.mktemp("c"))


def _compare(got, ref, keys):
    for k in keys:
        assert got[k] == pytest.approx(ref[k], abs=1e-4), k


def test_reproduce_reruns_fdelta_and_the_manifold_to_their_recorded_numbers(subset, tmp_path):
    """``jaxcontact reproduce``'s re-run (:func:`~jaxcontact.evaluation.reproduce.rerun_evaluations`) of the
    bundled f_δ and manifold, on the subset: the files it writes hold the numbers recorded before the package
    was reorganised (f_δ; the manifold at its own k and at the paper's k = 0), and the tables built with them
    take those rows from the re-run, saying so, the rest from the committed results."""
    from jaxcontact.evaluation import reproduce

    ref, ref0 = REFERENCE["manifold"], REFERENCE["manifold_k0"]
    assert jc.load_manifold().rules.drift_gain == ref["drift_gain"] and ref0["drift_gain"] == 0.0
    seconds = reproduce.rerun_evaluations(tmp_path / "r", subset, only=("fdelta", "manifold"), split="all",
                                          samples=ref["samples"], max_windows=ref["windows"])
    assert set(seconds) == {"fdelta/paper-bandai/result.json", "manifold/sequence-cpu/result.json",
                            "manifold/sequence-cpu/selection.json"}
    read = lambda rel: json.loads((tmp_path / "r" / rel).read_text())  # noqa: E731
    got = read("fdelta/paper-bandai/result.json")["held_out"]
    _compare(got, REFERENCE["fdelta"], ("precision", "recall", "scaled_precision", "scaled_recall", "frame_accuracy"))
    assert got["events"] == REFERENCE["fdelta"]["events"]
    keys = ("contact_precision", "contact_recall", "fmd_vel", "foot_skating", "foot_skating_data", "reconstruction_cm",
            "projection_contact_precision", "projection_contact_recall", "sample_diversity_cm",
            "feature_contact_precision", "feature_contact_recall")
    for got, want in ((read("manifold/sequence-cpu/selection.json")["test"], ref),
                      (read("manifold/sequence-cpu/result.json")["held_out"], ref0)):
        _compare(got, want, keys)
        assert (got["mode"], got["drift_gain"], got["events"]) == ("velocity", want["drift_gain"], want["events"])
    tables = {t.id: t for t in reproduce.build_tables(rerun=tmp_path / "r")}
    row = next(r for r in tables["supp-1"].rows if r.kind == "ours, bundled")
    assert row.source == "re-run: fdelta/paper-bandai/result.json"
    assert row.values["precision"] == pytest.approx(REFERENCE["fdelta"]["precision"], abs=1e-12)
    gen = next(r for r in tables["supp-5"].rows if r.kind == "ours, bundled")
    assert not gen.source.startswith("re-run")  # the generator was not re-run: its committed file
    diff = reproduce.compare_results(tmp_path / "r", reproduce.default_results())
    assert diff["fdelta/paper-bandai/result.json"]["shared"] >= 10  # five takes differ from the whole test split
    assert diff["fdelta/paper-bandai/result.json"]["max_difference"] > 1e-3


def test_bundled_style_classifier_and_generator_reproduce_their_recorded_numbers(subset):
    """Recorded with the bundled files by ``python experiments/transfer.py bundle`` (the whole test split:
    ``experiments/results/transfer/``)."""
    from jaxcontact.classifier import evaluate_classifier
    from jaxcontact.evaluation.transfer import evaluate_transfer

    clf = jc.load_style_classifier()
    got = evaluate_classifier(clf, subset, "all")
    ref = REFERENCE["classifier"]
    assert (got["clips"], got["windows"]) == (ref["clips"], ref["windows"])
    for k in ("clip_accuracy", "window_accuracy"):
        assert got[k] == pytest.approx(ref[k], abs=1e-3), k
    ref = REFERENCE["transfer"]
    got = evaluate_transfer(jc.load_transfer(), clf, subset, split=ref["split"], pairs=ref["pairs"], seed=ref["seed"],
                            experiments=("style",), factors=(1.0,), batch=ref["pairs"])
    for part, want in (("style", ref["style_1.0"]), ("zswap", ref["zswap"])):
        have = got[part]["1.0"] if part == "style" else got[part]
        for k in ("xz_cm", "angle_rad", "sa", "style_probability", "contact_precision", "contact_recall",
                  "foot_skating_data"):
            assert have[k] == pytest.approx(want[k], abs=1e-3), (part, k)
        # Fv averages over the outputs' own stance frames and the feet are locked on them, so labels that flip
        # with float rounding move Fv and FMD: at contact weight 0 the timing dial's change is 0 to float rounding,
        # and taking it as exactly 0 on the windows whose content does not walk moved Fv 0.1681 → 0.1665 and FMD
        # 1464 → 1481 on these pairs (the same Fv with that 0 left to rounding but one more f_δ reading compiled
        # in, 0.1664 with a debug print besides); the recorded whole-split figures are quoted to 2 and 3 digits
        assert have["foot_skating"] == pytest.approx(want["foot_skating"], rel=0.02), (part, "foot_skating")
        assert have["fmd"] == pytest.approx(want["fmd"], rel=0.02), (part, "fmd")


MODEL_FILES = {"fdelta": "fdelta_bandai", "manifold": "manifold_bandai", "transfer": "transfer_bandai",
               "style_classifier": "style_classifier_bandai"}
KIND = {"fdelta": "contact network f_δ", "manifold": "manifold", "transfer": "style-transfer generator",
        "style_classifier": "style classifier"}


@pytest.mark.parametrize("loader", list(MODEL_FILES))
def test_each_loader_refuses_the_other_bundled_files_naming_what_they_hold(loader, tmp_path):
    from jaxcontact.io.storage import ModelKindError

    load = getattr(jc, f"load_{loader}")
    models = Path(jc.__file__).parent / "data" / "models"
    for other, name in MODEL_FILES.items():
        if other != loader:
            with pytest.raises(ModelKindError, match=rf"{name}.msgpack holds a {re.escape(KIND[other])}, not a "
                                                     rf"{re.escape(KIND[loader])}$"):
                load(models / f"{name}.msgpack")
    # a parameter file whose metadata is empty is no jaxcontact model, not an f_δ
    (tmp_path / "x.msgpack").write_bytes((models / f"{MODEL_FILES[loader]}.msgpack").read_bytes()[:64])
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(ModelKindError, match=rf"x.msgpack: no jaxcontact metadata \(expected a {re.escape(KIND[loader])}\)"):
        load(tmp_path / "x.msgpack")


def test_the_models_refuse_clips_of_no_frames_or_another_skeleton():
    """Each bundled model named with the shape it was given (an empty clip was a ZeroDivisionError from
    inside a reshape; a clip of 10 joints a broadcasting error in the classifier)."""
    import numpy as np

    from jaxcontact.classifier.model import clip_logits

    f, m, clf = jc.load_fdelta(), jc.load_manifold(), jc.load_style_classifier()
    with pytest.raises(ValueError, match=r"f_δ takes hip signals of shape \(\.\.\., T, 3\) with at least one frame, got \(0, 3\)"):
        jc.fdelta.predict(f, np.zeros((0, 3), np.float32))
    with pytest.raises(ValueError, match=r"features must have at least one frame, got \(0, 252\)"):
        jc.manifold.encode(m, np.zeros((0, 21, 12), np.float32))
    with pytest.raises(ValueError, match=r"hip signals must be \(\.\.\., T, 3\) with at least one frame, got \(0, 3\)"):
        jc.manifold.decode(m, np.zeros(m.latent_shape(64), np.float32), np.zeros((0, 3), np.float32))
    for bad in ((0, 21, 12), (100, 10, 12), (100, 252)):
        with pytest.raises(ValueError, match=rf"the style classifier takes a clip's features \(F, 21, 12\) .*got \({bad[0]}, {bad[1]}"):
            clip_logits(clf, np.zeros(bad, np.float32))
    from helpers import count_compiles

    from jaxcontact.classifier.model import probabilities

    with count_compiles() as n:  # called eagerly, the classifier is one program per shape, not op by op
        p = probabilities(clf, np.zeros((3, clf.window, 21, 12), np.float32))
    assert n[0] <= 1 and p.shape == (3, len(clf.labels)), n[0]
