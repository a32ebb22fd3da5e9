"""The README's promises: its two set-up commands, and a field reference that matches the models."""

from pathlib import Path

from toolbox.scenario import readme_with_reference

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_field_reference_is_current():
    assert readme_with_reference(README) == README, (
        "README's scenario reference is stale: run `python -m toolbox.scenario --readme README.md`")


def test_readme_opens_with_the_two_commands_ci_runs():
    block = README.split("```bash\n", 1)[1].split("```", 1)[0].strip().splitlines()
    assert len(block) == 2
    run, test = block
    assert "pip install -e ." in run and "-m toolbox.run scenarios/" in run
    scenario = run.split("-m toolbox.run ", 1)[1].split()[0]
    assert (ROOT / scenario).is_file()
    assert test in (ROOT / ".ci" / "run").read_text(), ".ci/run must run the README's test command"
