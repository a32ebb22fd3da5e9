"""The README's promises: its two set-up commands, and a field reference that matches the models."""

import re
import subprocess
import sys
from pathlib import Path

from toolbox.scenario import EvaluationSettings
from toolbox.scenario.reference import (
    README_MARKERS,
    class_description,
    models,
    readme_with_reference,
    reference_markdown,
)

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
SENTENCE_END = re.compile(r"[.!?][\"')\]`]*$")


def test_field_reference_is_current():
    assert readme_with_reference(README) == README, (
        "README's scenario reference is stale: run `python -m toolbox.scenario.reference --readme README.md`")


def test_reference_prints_every_default_as_its_value():
    reference = reference_markdown()
    assert "PydanticUndefined" not in reference
    row = next(line for line in reference.splitlines() if line.startswith("| `closed_loop_slots` | list of int |"))
    assert row.split(" | ")[2] == "`[]`"  # a default_factory, called
    assert EvaluationSettings.model_fields["closed_loop_slots"].default_factory is list


def test_class_descriptions_are_whole_sentences():
    lines = reference_markdown().splitlines()
    headings = [i for i, line in enumerate(lines) if line.startswith("#### ")]
    assert len(headings) == len(models())
    for i in headings:
        following = next(line for line in lines[i + 1:] if line)
        if following.startswith("| key |"):  # a model without a docstring
            continue
        assert SENTENCE_END.search(following), f"{lines[i]}: description stops mid-sentence: {following!r}"
    for model in models():
        assert "\n" not in class_description(model)


def test_both_entry_points_regenerate_the_readme_block(tmp_path):
    start, end = README_MARKERS
    stale = f"# title\n\n{start}\nold\n{end}\n\ntail\n"
    for module in ("toolbox.scenario", "toolbox.scenario.reference"):
        readme = tmp_path / f"{module}.md"
        readme.write_text(stale, encoding="utf-8")
        subprocess.run([sys.executable, "-m", module, "--readme", str(readme)], check=True, cwd=ROOT)
        assert readme.read_text(encoding="utf-8") == readme_with_reference(stale)
        assert readme.read_text(encoding="utf-8").endswith(f"{end}\n\ntail\n")


def test_readme_opens_with_the_two_commands_ci_runs():
    block = README.split("```bash\n", 1)[1].split("```", 1)[0].strip().splitlines()
    assert len(block) == 2
    run, test = block
    assert "pip install -e ." in run and "-m toolbox.run scenarios/" in run
    scenario = run.split("-m toolbox.run ", 1)[1].split()[0]
    assert (ROOT / scenario).is_file()
    assert test in (ROOT / ".ci" / "run").read_text(), ".ci/run must run the README's test command"
