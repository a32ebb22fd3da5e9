"""The synthetic domain (see :mod:`toolbox.synthetic`)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolbox.conseqopt import GroupedProblem, SyntheticSample
from toolbox.domain import Evaluation, Features
from toolbox.synthetic.config import SyntheticConfig


@dataclass(frozen=True)
class SyntheticEnvironment:
    split: str
    index: int
    sample: SyntheticSample  # one environment (row 0)


class SyntheticDomain:
    """:class:`toolbox.conseqopt.GroupedProblem` as a domain: one sample per environment."""

    def __init__(self, config: SyntheticConfig, random_seed: int):
        self.config = config
        self.random_seed = random_seed
        self.problem = GroupedProblem(
            n_actions=config.n_actions, n_groups=config.n_groups, n_features=config.n_features,
            penalty=config.penalty, member_success=config.member_success,
            score_noise=config.score_noise, problem_seed=config.problem_seed,
        )

    def action_ids(self) -> list[str]:
        return [f"a{i:02d}_g{g}" for i, g in enumerate(self.problem.groups)]

    def reference_ids(self) -> list[str]:
        return ["first_action"]

    def evaluation_key(self) -> dict:
        return {"domain": "synthetic", "config": self.config.model_dump(mode="json", exclude={"delay_s"})}

    def environment(self, split: str, index: int, seed: np.random.SeedSequence) -> SyntheticEnvironment:
        return SyntheticEnvironment(split, index, self.problem.sample(1, random_state=seed))

    def evaluate(self, environment: SyntheticEnvironment, action_ids: Sequence[str]) -> list[Evaluation]:
        t0 = time.perf_counter()
        if self.config.delay_s:
            time.sleep(self.config.delay_s)
        index = {a: i for i, a in enumerate(self.action_ids())}
        index["first_action"] = 0
        spent = (time.perf_counter() - t0) / max(len(action_ids), 1)
        out = []
        for action in action_ids:
            if action not in index:
                raise ValueError(f"unknown action id {action!r}; choices: {sorted(index)}")
            i = index[action]
            ok = bool(environment.sample.success[0, i])
            out.append(Evaluation(cost=float(environment.sample.costs[0, i]), success=ok,
                                  time_s=spent, status="success" if ok else "group failed"))
        return out

    def features(self, environment: SyntheticEnvironment) -> Features:
        return Features(X=environment.sample.X[0], F=environment.sample.F[0])
