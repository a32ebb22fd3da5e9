"""Scenario section of the synthetic domain (``domain: {kind: synthetic}``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from toolbox.scenario.schema import StrictModel
from toolbox.workload import Workload


class SyntheticConfig(StrictModel):
    """Groups of actions that fail together; which group works depends on the context."""

    kind: Literal["synthetic"]
    n_actions: int = Field(30, ge=2, le=10_000)
    """Actions in the library; action i belongs to group i % n_groups."""
    n_groups: int = Field(6, ge=1, le=10_000)
    """Groups of actions that fail together; at most n_actions (a group has a member)."""
    n_features: int = Field(17, ge=9, le=1000)
    """Dimension of the context features X (at least 9); per-action features always have 17."""
    penalty: float = Field(40.0, gt=0, le=1e6, description="cost of a failed action; at most 1e6")
    member_success: float = Field(0.95, ge=0, le=1)
    """Probability that a member of a working group succeeds."""
    score_noise: float = Field(0.7, ge=0, le=1000)
    """Standard deviation of the noise on the latent group scores: what the features cannot
    explain; at most 1000 (the scores are of order 1)."""
    problem_seed: int = Field(0, ge=0, description="fixes the problem's structure")
    delay_s: float = Field(0.0, ge=0, le=10,
                           description="seconds each environment's evaluation takes (to try "
                                       "parallelism and resume on a cheap domain); (train + "
                                       "test) x delay_s at most a day")

    @model_validator(mode="after")
    def _groups_have_members(self) -> SyntheticConfig:
        if self.n_groups > self.n_actions:
            raise ValueError(f"n_groups: must be <= n_actions ({self.n_actions}): every group "
                             f"needs an action; found {self.n_groups}")
        return self

    def workload(self) -> Workload:
        """What one environment costs (``toolbox.workload``): every action and the reference
        ``first_action`` store their outcomes and 17 per-action features, the environment its
        ``n_features`` context features."""
        return Workload(actions=self.n_actions + 1, actions_from="domain.n_actions + 1 reference",
                        numbers_per_evaluation=20, numbers_from="17 features and 3 outcomes",
                        numbers_per_environment=self.n_features, features_per_action=17,
                        delay_s=self.delay_s,
                        delay_from="domain.delay_s")
