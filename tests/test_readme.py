"""The README's and the manual's promises: the two set-up commands, a short README whose links
reach the manual, a manual whose pages are all in its navigation, and reference pages (scenario
fields, commands) that match the code."""

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from toolbox.scenario import EvaluationSettings
from toolbox.scenario.reference import (
    README_MARKERS,
    REFERENCE_PAGE,
    class_description,
    models,
    readme_with_reference,
    reference_markdown,
)

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = (ROOT / "README.md").read_text(encoding="utf-8")
SENTENCE_END = re.compile(r"[.!?][\"')\]`]*$")
README_LIMIT_BYTES = 25_000
LINK = re.compile(r"\]\(([^)\s]+)\)")


def test_field_reference_is_current():
    page = (ROOT / REFERENCE_PAGE).read_text(encoding="utf-8")
    assert page.count(README_MARKERS[0]) == 1 and page.count(README_MARKERS[1]) == 1
    assert readme_with_reference(page) == page, (
        f"the scenario reference is stale: run `python -m toolbox.scenario.reference --readme {REFERENCE_PAGE}`")


def test_the_reference_lives_in_the_manual_alone():
    assert README_MARKERS[0] not in README
    assert REFERENCE_PAGE in README


def test_a_pattern_is_printed_as_code():
    row = next(line for line in reference_markdown().splitlines() if line.startswith("| `name` | str |"))
    assert "pattern `^[A-Za-z0-9][A-Za-z0-9_.-]*$`" in row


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


def _first_bash_block(text: str) -> list[str]:
    return text.split("```bash\n", 1)[1].split("```", 1)[0].strip().splitlines()


def test_readme_opens_with_the_two_commands_ci_runs():
    block = _first_bash_block(README)
    assert len(block) == 2
    run, test = block
    assert "pip install -e ." in run and "-m toolbox.run scenarios/" in run
    scenario = run.split("-m toolbox.run ", 1)[1].split()[0]
    assert (ROOT / scenario).is_file()
    assert test in (ROOT / ".ci" / "run").read_text(), ".ci/run must run the README's test command"


def test_the_manual_opens_with_the_same_commands():
    assert _first_bash_block((DOCS / "index.md").read_text(encoding="utf-8")) == _first_bash_block(README)
    run = _first_bash_block(README)[0]
    assert run in (DOCS / "tutorials" / "quickstart.md").read_text(encoding="utf-8")


def test_readme_is_a_short_guide():
    assert len((ROOT / "README.md").read_bytes()) <= README_LIMIT_BYTES


def _nav_pages(entries) -> list[str]:
    pages = []
    for entry in entries:
        value = next(iter(entry.values())) if isinstance(entry, dict) else entry
        pages += _nav_pages(value) if isinstance(value, list) else [value]
    return pages


def test_every_page_is_in_the_navigation_and_every_entry_is_a_page():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    nav = _nav_pages(config["nav"])
    pages = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md"))
    assert sorted(nav) == pages
    assert len(nav) == len(set(nav))


def test_every_committed_study_has_a_results_page():
    studies = sorted(p.parent.name for p in (ROOT / "reports").glob("*/results.json"))
    assert studies
    for name in studies:
        page = (DOCS / "results" / f"{name}.md").read_text(encoding="utf-8")
        assert f"reports/{name}/" in page


def test_relative_links_reach_files():
    sources = [ROOT / "README.md", *DOCS.rglob("*.md")]
    checked = 0
    for source in sources:
        for target in LINK.findall(source.read_text(encoding="utf-8")):
            if target.startswith(("http://", "https://", "#")):
                continue
            path = (source.parent / target.split("#", 1)[0]).resolve()
            assert path.is_file(), f"{source.relative_to(ROOT)}: link to a missing file: {target}"
            checked += 1
    assert checked > 50


def test_readme_links_into_every_section_of_the_manual():
    for section in ("tutorials", "howto", "reference", "results", "design"):
        assert f"](docs/{section}/" in README, section


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, DOCS / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _commands_help():
    return _script("commands_help")


def test_results_pages_are_generated_from_the_committed_results():
    pages = _script("results_pages").pages()
    committed = {p.parent.name for p in (ROOT / "reports").glob("*/results.json")}
    assert {p.stem for p in pages} == committed | {"mbm_panda_ablation"} and len(committed) >= 1
    for path, text in pages.items():
        assert path.read_text(encoding="utf-8") == text, (
            f"{path.relative_to(ROOT)} is stale: run `python docs/scripts/results_pages.py`")
        nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
        assert f"results/{path.name}" in nav, f"{path.name} is not in mkdocs.yml's nav"


@pytest.mark.slow
def test_commands_page_is_current():
    module = _commands_help()
    assert module.PAGE.read_text(encoding="utf-8") == module.page_text(), (
        "docs/reference/commands.md is stale: run `python docs/scripts/commands_help.py`")


def test_ci_builds_the_manual_strictly():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert ".venv/bin/pip install -e '.[docs]'" in ci
    assert ".venv/bin/mkdocs build --strict" in ci


def test_the_tours_scenario_loads(tmp_path):
    from toolbox.scenario import load_scenario

    text = README.split("Save this as `mine.yaml`:\n\n```yaml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "mine.yaml"
    path.write_text(text, encoding="utf-8")
    scenario = load_scenario(path)
    assert scenario.name == "mine" and scenario.domain.kind == "synthetic"
    assert "python -m toolbox.scenario check mine.yaml" in README
