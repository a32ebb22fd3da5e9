"""The domain contract over every registered domain, and a domain registered from a test.

:func:`toolbox.domain_check.check_domain` runs on each built-in domain (small settings) and on
a toy domain defined in this file alone: registering it makes ``domain.kind: coin_test`` a
valid scenario, and the whole pipeline runs on it without any change to the toolbox.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
import pytest
from pydantic import Field

from toolbox import pipeline, registry
from toolbox.domain import Evaluation, Features
from toolbox.domain_check import check_domain
from toolbox.evaluation import build_domain
from toolbox.scenario import ScenarioError, load_scenario
from toolbox.scenario.schema import StrictModel

from tests.conftest import SCENARIOS


class CoinConfig(StrictModel):
    """Actions are biased coins; the context says which ones are heads-up today."""

    kind: Literal["coin_test"]
    n_actions: int = Field(6, ge=2)


class CoinDomain:
    """Action ``i`` succeeds when bit ``i`` of the environment's draw is set."""

    def __init__(self, config: CoinConfig, random_seed: int):
        self.config, self.random_seed = config, random_seed

    def action_ids(self) -> list[str]:
        return [f"coin{i}" for i in range(self.config.n_actions)]

    def reference_ids(self) -> list[str]:
        return ["coin0_again"]

    def evaluation_key(self) -> dict:
        return {"config": self.config.model_dump(mode="json")}

    def environment(self, split, index, seed):
        return np.random.default_rng(seed).random(self.config.n_actions)

    def evaluate(self, environment, action_ids):
        t0 = time.perf_counter()
        out = []
        for a in action_ids:
            i = 0 if a == "coin0_again" else int(a[4:])
            ok = bool(environment[i] > 0.5)
            out.append(Evaluation(cost=1.0 if ok else 10.0, success=ok,
                                  time_s=time.perf_counter() - t0, status="heads" if ok else "tails"))
        return out

    def features(self, environment):
        return Features(X=np.round(environment, 1))


@pytest.fixture
def coin_domain():
    registry.register("coin_test", config="tests.test_domains:CoinConfig",
                      domain="tests.test_domains:CoinDomain")
    yield
    registry.unregister("coin_test")


COIN_SCENARIO = """\
name: coins
random_seed: 3
train: 60
test: 20
slots: 2
domain: {kind: coin_test, n_actions: 5}
methods:
  - {kind: conseqopt_classifier}
  - {kind: static_greedy}
  - {kind: reference, action: coin0_again}
report: {recordings: 0, bootstrap_resamples: 200}
"""


def test_a_domain_registered_from_a_test_runs_the_whole_pipeline(coin_domain, tmp_path):
    path = tmp_path / "coins.yaml"
    path.write_text(COIN_SCENARIO)
    scenario = load_scenario(path)
    check_domain(build_domain(scenario))
    results = pipeline.run(scenario, tmp_path / "out", workers=1)
    assert results["sizes"] == {"train": 60, "test": 20, "n_actions": 5, "new_actions": 0,
                                "n_references": 1, "slots": 2}
    assert set(results["methods"]) == {"conseqopt_classifier", "static_greedy", "reference", "oracle",
                                       "oracle (library only)"}
    # the reference method lists its column in every slot; the oracle never does worse
    assert np.all(np.asarray(results["methods"]["reference"]["test_lists"]) == 5)
    oracle = results["methods"]["oracle"]["slots"]["value"]["mean"]
    static = results["methods"]["static_greedy"]["slots"]["value"]["mean"]
    assert all(o >= s - 1e-12 for o, s in zip(oracle, static))
    assert results["assets"] == []  # the entry names no report assets


def test_unregistered_kind_is_a_located_error_with_a_suggestion(tmp_path):
    path = tmp_path / "coins.yaml"
    path.write_text(COIN_SCENARIO)
    with pytest.raises(ScenarioError, match=r"coins\.yaml:6:\d+: domain\.kind: unknown kind 'coin_test'"):
        load_scenario(path)
    with pytest.raises(ValueError, match="did you mean 'navigation'"):
        registry.entry("navigaton")


def test_register_rejects_a_taken_kind_and_a_config_without_its_kind():
    with pytest.raises(ValueError, match="already registered"):
        registry.register("synthetic", config="tests.test_domains:CoinConfig",
                          domain="tests.test_domains:CoinDomain")
    with pytest.raises(ValueError, match=r"needs a field `kind: Literal\['coin_other'\]`"):
        registry.register("coin_other", config="tests.test_domains:CoinConfig",
                          domain="tests.test_domains:CoinDomain")
    assert "coin_other" not in registry.kinds()


def test_check_domain_catches_a_nondeterministic_domain(coin_domain):
    class Noisy(CoinDomain):
        def environment(self, split, index, seed):
            return np.random.default_rng().random(self.config.n_actions)  # ignores the seed

    with pytest.raises(AssertionError, match="differ"):
        check_domain(Noisy(CoinConfig(kind="coin_test"), 0))


def _quickstart(kind: str):
    path = next(p for p in SCENARIOS if p.name == f"quickstart_{kind}.yaml")
    return load_scenario(path)


@pytest.mark.parametrize("kind", registry.kinds())
def test_every_registered_domain_keeps_the_contract(kind):
    scenario = _quickstart(kind)
    if kind == "manipulation":  # the complete planner behind the list has a wall-clock limit
        section = scenario.domain
        scenario = scenario.model_copy(update={"domain": section.model_copy(
            update={"fallback": section.fallback.model_copy(update={"enabled": False})})})
    domain = build_domain(scenario)
    check_domain(domain, indices=(0,), max_actions=3 if kind == "manipulation" else None)
