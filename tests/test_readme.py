"""The README's first two commands are the ones newcomers and CI run, and every Python block of the README and
of docs/ runs as written, each page on its own."""

import re

import pytest
from helpers import ROOT

DOC_PAGES = ["README.md"] + sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))


def readme_commands():
    text = (ROOT / "README.md").read_text()
    blocks = text.split("```bash\n")[1:3]
    return [b.split("\n```")[0].strip() for b in blocks]


def test_ci_runs_the_readme_test_command():
    main_cmd, test_cmd = readme_commands()
    assert "pytest" in test_cmd and "jaxcontact" in main_cmd
    ci = (ROOT / ".ci" / "run").read_text()
    assert test_cmd in ci.splitlines()


def test_readme_main_command_runs_the_demo():
    """The first command ends in ``jaxcontact demo`` (tests/cli/test_cli_demo.py runs it on short clips)."""
    main_cmd, _ = readme_commands()
    assert main_cmd.split("&&")[-1].split() == ["jaxcontact", "demo"]


def test_readme_is_a_front_door():
    """At most 150 lines, and every relative link of the README and docs/ points at a file of the project."""
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150
    for page in DOC_PAGES:
        path = ROOT / page
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", path.read_text()):
            if not target.startswith(("http://", "https://")):
                assert (path.parent / target).exists(), f"{page} links to {target}, which does not exist"


def python_blocks(page):
    text = (ROOT / page).read_text()
    return [b.split("\n```")[0] for b in text.split("```python\n")[1:]]


def run_page(page, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    ns = {}
    for block in python_blocks(page):
        code = block.replace('"walk.bvh.gz"', f'"{ROOT}/jaxcontact/data/clips/dataset-1_walk_normal_001.bvh.gz"')
        for name in ("copy.bvh", "styled.bvh", "switched.bvh"):
            code = code.replace(f'"{name}"', f'"{tmp_path}/{name}"')
        exec(compile(code, page, "exec"), ns)
    return ns


PAGES_WITH_CODE = [p for p in DOC_PAGES if python_blocks(p)]


@pytest.mark.parametrize("page", PAGES_WITH_CODE)
def test_python_examples_run(page, tmp_path, monkeypatch, capsys):
    """Each page's Python blocks run as written (from the project root, files written to a temporary
    folder), and the claims around them hold."""
    import jax.numpy as jnp
    import numpy as np

    from jaxcontact import load_bvh as jc_load

    ns = run_page(page, tmp_path, monkeypatch)
    if page == "README.md":
        # the content's skeleton and length; the dials and the rules make a difference; the edit is judged on
        # the animation it returns, and what it prints is that verdict
        walk, styled = ns["walk"], ns["styled"]
        assert styled.skeleton.names == walk.skeleton.names and styled.num_frames == walk.num_frames
        assert np.abs(ns["dialled"].global_positions() - styled.global_positions()).max() > 1.0
        assert np.abs(ns["paper"].global_positions() - styled.global_positions()).max() > 0.1
        assert jc_load(tmp_path / "styled.bvh").num_frames == walk.num_frames
        report, switched = ns["report"], ns["switched"]
        assert switched.num_frames == 120 and len(report.events) > 0
        assert capsys.readouterr().out.split() == [str(report.realised), str(report.events_realised),
                                                   str(len(report.events))]
    elif page == "docs/api.md":
        assert ns["states"].shape == (64, 2) and ns["y"].shape == (64, 252) and ns["pos"].shape == (64, 21, 3)
        assert bool(jnp.all(jnp.isfinite(ns["g"]))) and float(jnp.abs(ns["g"]).max()) > 0
        np.testing.assert_array_equal(ns["states"], ns["p"] > 0.5)
        assert (tmp_path / "copy.bvh").is_file()
        walk, faster = ns["walk"], ns["faster"]
        assert faster.num_frames == walk.num_frames == 120 and ns["along"].skeleton.names == walk.skeleton.names
        hips = walk.skeleton.index("Hips")
        travel = lambda m: np.linalg.norm(np.diff(m.global_positions()[:, hips][:, [0, 2]], axis=0), axis=-1).sum()
        assert travel(faster) > 1.1 * travel(walk)
    elif page == "docs/control.md":
        assert ns["feats8"].shape == (8, 64, 252) and ns["report8"].agreement.shape == (8,)
        assert float(ns["report8"].agreement[0]) > 0.9  # the clip's own pattern: f_δ's states are close to it
        # jax.vmap(edit_contacts) over the 8 patterns equals 8 single calls (ĥ, decoded features, states, reports)
        from jaxcontact import control

        m, f, x, h = ns["m"], ns["f"], ns["x"], ns["h"]
        for k in range(8):
            single = control.edit_contacts(m, f, x, h, ns["targets"][k], max_steps=16)
            np.testing.assert_allclose(ns["h_hat8"][k], single[1], atol=2e-4 * float(jnp.abs(h).max()))
            np.testing.assert_allclose(ns["feats8"][k], single[0], atol=1e-3 * float(jnp.abs(x).max()))
            np.testing.assert_array_equal(ns["states8"][k], single[2])
            assert int(ns["report8"].steps[k]) == int(single[3].steps)
            assert int(ns["report8"].result[k]) == int(single[3].result)
    elif page == "docs/transfer.md":
        assert ns["out"][0].shape == (64, 21, 12) and ns["feats"].shape[0] == ns["content"].num_frames
    elif page == "docs/torch.md":
        assert ns["back"].config == ns["m"].config


def test_every_result_path_the_pages_name_exists():
    """Each ``experiments/results/...`` path written in the README, docs/, the results' notes and the models'
    README is a file or folder of the project (a moved or renamed run would break the reader's trail)."""
    pages = [ROOT / "README.md", ROOT / "jaxcontact" / "data" / "models" / "README.md",
             *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "experiments" / "results").glob("*/*.md"))]
    missing = []
    for page in pages:
        for path in re.findall(r"`(experiments/results/[^`\s]+)`", page.read_text()):
            path = path.rstrip(".,;:)")
            if not any(c in path for c in "<*{") and not (ROOT / path).exists():
                missing.append(f"{page.relative_to(ROOT)}: {path}")
    assert not missing, "\n".join(missing)
