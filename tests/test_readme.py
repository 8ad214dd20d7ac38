"""The README's first two commands are the ones newcomers and CI run."""

from helpers import ROOT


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


def readme_python_blocks():
    text = (ROOT / "README.md").read_text()
    return [b.split("\n```")[0] for b in text.split("```python\n")[1:]]


def test_readme_python_examples_run(tmp_path, monkeypatch):
    """Each Python example of the README runs as written (from the project root, files written to a
    temporary folder), and the pytree example's claims hold: among them, the vmapped contact edit over eight
    patterns equals eight single calls."""
    import jax.numpy as jnp
    import numpy as np

    from jaxcontact import load_bvh as jc_load

    blocks = readme_python_blocks()
    assert len(blocks) >= 2
    monkeypatch.chdir(ROOT)
    ns = {}
    for block in blocks:
        code = block.replace('"walk.bvh.gz"', f'"{ROOT}/jaxcontact/data/clips/dataset-1_walk_normal_001.bvh.gz"')
        code = code.replace('"copy.bvh"', f'"{tmp_path}/copy.bvh"').replace('"styled.bvh"', f'"{tmp_path}/styled.bvh"')
        exec(compile(code, "README.md", "exec"), ns)
    assert ns["states"].shape == (64, 2) and ns["y"].shape == (64, 252) and ns["pos"].shape == (64, 21, 3)
    assert bool(jnp.all(jnp.isfinite(ns["g"]))) and float(jnp.abs(ns["g"]).max()) > 0
    np.testing.assert_array_equal(ns["states"], ns["p"] > 0.5)
    assert ns["feats8"].shape == (8, 64, 252) and ns["report8"].agreement.shape == (8,)
    assert float(ns["report8"].agreement[0]) > 0.9  # the clip's own pattern: f_δ's states are close to it already
    # jax.vmap(edit_contacts) over the 8 patterns equals 8 single calls (ĥ, decoded features, states, reports)
    from jaxcontact import control

    m, f, x, h = ns["m"], ns["f"], ns["x"], ns["h"]
    for k in range(8):
        single = control.edit_contacts(m, f, x, h, ns["targets"][k], max_steps=16)
        np.testing.assert_allclose(ns["h_hat8"][k], single[1], atol=2e-4 * float(jnp.abs(h).max()))
        np.testing.assert_allclose(ns["feats8"][k], single[0], atol=1e-3 * float(jnp.abs(x).max()))
        np.testing.assert_array_equal(ns["states8"][k], single[2])
        assert int(ns["report8"].steps[k]) == int(single[3].steps) and int(ns["report8"].result[k]) == int(single[3].result)
    assert (tmp_path / "copy.bvh").is_file()
    # the whole-motion example: the content's skeleton and length, and the dials and rules make a difference
    walk, styled = ns["walk"], ns["styled"]
    assert styled.skeleton.names == walk.skeleton.names and styled.num_frames == walk.num_frames
    assert np.abs(ns["dialled"].global_positions() - styled.global_positions()).max() > 1.0
    assert jc_load(tmp_path / "styled.bvh").num_frames == walk.num_frames
