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


def test_readme_main_command_names_a_bundled_file():
    main_cmd, _ = readme_commands()
    path = main_cmd.split("jaxcontact ", 1)[1].split()[-1]
    assert (ROOT / path).is_file(), path
