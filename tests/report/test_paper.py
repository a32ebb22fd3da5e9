"""The paper beside us: the scenario's ``report.paper`` claims, our side read from results.json,
verdicts checked against the numbers, located errors, and re-rendering with ``--scenario``."""

import json
import re

import pytest

from tests.conftest import ROOT
from toolbox import pipeline
from toolbox.scenario.claims import PaperComparison
from toolbox.report.__main__ import main
from toolbox.report.paper import check_outcome, paper_rows, paper_section, with_claims
from toolbox.scenario import ScenarioError, load_scenario

BASE = (ROOT / "scenarios" / "quickstart_synthetic.yaml").read_text(encoding="utf-8")
SMALL = BASE.replace("train: 310", "train: 60").replace("test: 212", "test: 30")
CLAIMS = """\
  paper:
    source: A paper, Fig. 3
    claims:
      - claim: ConSeqOpt fails less often than the first action alone
        paper: 16 / 212 failures
        ours:
          - {method: ConSeqOpt regression, metric: failures, k: 3}
          - {method: ConSeqOpt regression, metric: best_cost_vs_fixed, k: 1}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: failures, k: 3}
            below: {method: first action only, metric: failures, k: 1}
        verdict: reproduced
        reason: On the synthetic problem.
"""


def _write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _results(failures=(9.0, 5.0, 2.0), first=(30.0, 30.0, 30.0)) -> dict:
    def slots(f):
        return {"failures": {"mean": list(f), "low": [x - 1 for x in f], "high": [x + 1 for x in f]},
                "best_cost": {"mean": [4.0, 3.0, 2.0], "low": [3.5, 2.5, 1.5], "high": [4.5, 3.5, 2.5]}}
    paper = PaperComparison.model_validate({"source": "A paper", "claims": [
        {"claim": "fewer failures", "paper": "16 / 212",
         "ours": [{"method": "learned", "metric": "failures", "k": 3},
                  {"method": "learned", "metric": "closed_loop_success", "n": 5}],
         "checks": [{"quantity": {"method": "learned", "metric": "failures", "k": 3},
                     "below": {"method": "first", "metric": "failures", "k": 1}}],
         "verdict": "reproduced", "reason": "It does."}]})
    results = {"scenario": {"settings": {"report": {}}}, "sizes": {"test": 40, "slots": 3},
               "methods": {"learned": {"kind": "conseqopt_regressor", "slots": slots(failures)},
                           "first": {"kind": "reference", "slots": slots(first)}},
               "closed_loop": {"5": {"summary": {"runs": 40, "baseline": "first", "methods": {
                   "learned": {"mean_cost": 10.0, "low": 9.0, "high": 11.0, "success_rate": 0.75}}}}}}
    return with_claims(results, paper)


def test_the_table_reads_our_side_from_results_json():
    page = paper_section(_results())
    assert "The paper beside us" in page and "16 / 212" in page and "A paper" in page
    assert "learned: failures at k = 3: <b>2 / 40 [1, 3]</b>" in page
    assert "success (runs reaching the goal) at N = 5: <b>75.0%" in page
    assert "Reproduced: It does." in page and "class=warn" not in page
    changed = paper_section(_results(failures=(9.0, 5.0, 7.0)))
    assert "failures at k = 3: <b>7 / 40 [6, 8]</b>" in changed and "2 / 40" not in changed


def test_a_written_verdict_the_numbers_contradict_is_flagged():
    rows = paper_rows(_results(failures=(9.0, 5.0, 40.0)))  # learned fails more than "first"
    assert rows[0]["outcome"] == "contradicted" and rows[0]["verdict"] == "reproduced"
    assert rows[0]["warnings"] == ["report.paper.claims.0.verdict: written 'reproduced', but a check "
                                   "is contradicted with 95% confidence"]
    assert "⚠ report.paper.claims.0.verdict" in paper_section(_results(failures=(9.0, 5.0, 40.0)))
    overlapping = paper_rows(_results(failures=(9.0, 5.0, 29.5)))[0]
    assert overlapping["outcome"] == "undecided" and "within noise" in overlapping["warnings"][0]


def test_without_a_written_verdict_the_checks_decide_and_missing_quantities_are_named():
    results = _results()
    claim = results["scenario"]["settings"]["report"]["paper"]["claims"][0]
    claim.update(verdict=None, reason="")
    claim["ours"].append({"method": "learnd", "metric": "closed_loop_cost", "n": 5, "k": None})
    row = paper_rows(results)[0]
    assert row["sentence"] == "Reproduced: every check holds with 95% confidence."
    assert row["warnings"] == ["report.paper.claims.0.ours.2: not in results.json: closed_loop at "
                               "N = 5 has no 'learnd' (did you mean 'learned'?)"]
    claim["checks"][0]["below"] = 0.5
    assert paper_rows(results)[0]["sentence"].startswith("Not reproduced: a check is contradicted")


def test_check_outcomes_compare_whole_intervals():
    assert check_outcome({"mean": 1, "low": 0, "high": 2}, 3, below=True) == "holds"
    assert check_outcome({"mean": 1, "low": 0, "high": 2}, {"mean": 2, "low": 1.5, "high": 3}, below=True) == "undecided"
    assert check_outcome({"mean": 5, "low": 4, "high": 6}, 3, below=True) == "contradicted"
    assert check_outcome({"mean": 5, "low": 4, "high": 6}, 3, below=False) == "holds"


@pytest.mark.parametrize("edit, token, message", [
    (lambda t: t.replace("- {method: ConSeqOpt regression, metric: failures",
                         "- {method: ConSeqOpt regresion, metric: failures", 1),
     "regresion", r"report\.paper\.claims\.0\.ours\.0\.method: no method 'ConSeqOpt regresion' in this "
     r"scenario \(did you mean 'ConSeqOpt regression'\?\)"),
    (lambda t: t.replace("metric: failures, k: 1}", "metric: failures, k: 4}"),
     "k: 4", r"report\.paper\.claims\.0\.checks\.0\.below\.k: must be in \[1, slots=3\]; found 4"),
    (lambda t: t.replace("metric: best_cost_vs_fixed, k: 1", "metric: closed_loop_cost, n: 2"),
     "n: 2", r"report\.paper\.claims\.0\.ours\.1\.n: must be one of the closed-loop budgets \[3\]"),
    (lambda t: t.replace("metric: best_cost_vs_fixed, k: 1", "metric: best_cost_fixed, k: 1"),
     "best_cost_fixed", r"report\.paper\.claims\.0\.ours\.1\.metric: Input should be .*\(did you mean "
     r"'best_cost_vs_fixed'\?\)"),
    (lambda t: t.replace("        verdict: reproduced\n        reason: On the synthetic problem.\n", "")
     .replace("        checks:\n", "        chekcs:\n"),
     "chekcs", r"report\.paper\.claims\.0\.chekcs: unknown key \(did you mean 'checks'\?\)"),
], ids=["unknown-method", "k-beyond-slots", "not-a-budget", "unknown-metric", "misspelt-key"])
def test_a_claim_naming_what_the_scenario_lacks_is_a_located_error(tmp_path, edit, token, message):
    text = edit(BASE + CLAIMS)
    line = next(i for i, row in enumerate(text.splitlines(), 1) if token in row)
    with pytest.raises(ScenarioError) as err:
        load_scenario(_write(tmp_path, text))
    first = str(err.value).splitlines()[0]
    assert re.match(rf"{re.escape(str(tmp_path / 's.yaml'))}:{line}:\d+: {message}", first), first


def test_the_paper_block_changes_neither_the_hash_nor_the_evaluation_key(tmp_path):
    plain, with_paper = load_scenario(_write(tmp_path, BASE, "a.yaml")), load_scenario(_write(tmp_path, BASE + CLAIMS))
    assert with_paper.report.paper is not None and plain.digest() == with_paper.digest()
    assert plain.digest() != load_scenario(_write(tmp_path, BASE.replace("seed: 7", "seed: 8"), "b.yaml")).digest()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("paper")
    scenario = load_scenario(_write(folder, SMALL, "small.yaml"))
    scenario = scenario.model_copy(update={"report": scenario.report.model_copy(update={"bootstrap_resamples": 200})})
    out = folder / "run"
    pipeline.run(scenario, out, workers=1)
    return folder, out


def test_rerendering_takes_the_claims_of_the_runs_own_scenario(run_dir, capsys):
    folder, out = run_dir
    assert main([str(out)]) == 0 and "The paper beside us" not in (out / "index.html").read_text(encoding="utf-8")
    good = _write(folder, SMALL.replace("report:\n  recordings: 0\n",
                                        "report:\n  recordings: 0\n  bootstrap_resamples: 200\n") + CLAIMS, "good.yaml")
    capsys.readouterr()
    assert main([str(out), "--scenario", str(good)]) == 0
    page = (out / "index.html").read_text(encoding="utf-8")
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    ours = results["methods"]["ConSeqOpt regression"]["slots"]["failures"]["mean"][2]
    assert "The paper beside us" in page and f"ConSeqOpt regression: failures at k = 3: <b>{ours:.0f} / 30" in page
    assert results["scenario"]["settings"]["report"]["paper"] is None  # results.json is left as it was
    foreign = _write(folder, BASE + CLAIMS, "foreign.yaml")  # 310 / 212 environments: another run
    assert main([str(out), "--scenario", str(foreign)]) == 2
    err = capsys.readouterr().err
    assert f"{foreign}:1:1: not the scenario of" in err and "train is 310 here, 60 in the run" in err


def test_rerendering_prints_each_warning_at_its_line(run_dir, capsys):
    folder, out = run_dir
    text = SMALL.replace("report:\n  recordings: 0\n", "report:\n  recordings: 0\n  bootstrap_resamples: 200\n")
    text += CLAIMS.replace("below: {method: first action only, metric: failures, k: 1}", "below: 0")
    capsys.readouterr()
    assert main([str(out), "--scenario", str(_write(folder, text, "warn.yaml"))]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and re.match(rf"warning: {re.escape(str(folder / 'warn.yaml'))}:\d+:\d+: "
                                      r"report\.paper\.claims\.0\.verdict: written 'reproduced', but", err[0])
