"""Scenario section of the synthetic domain (``domain: {kind: synthetic}``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from toolbox.schema import StrictModel


class SyntheticConfig(StrictModel):
    """Groups of actions that fail together; which group works depends on the context."""

    kind: Literal["synthetic"]
    n_actions: int = Field(30, ge=2, le=10_000)
    n_groups: int = Field(6, ge=1, le=10_000)
    n_features: int = Field(17, ge=9, le=1000)
    penalty: float = Field(40.0, gt=0, description="cost of a failed action")
    member_success: float = Field(0.95, ge=0, le=1)
    score_noise: float = Field(0.7, ge=0)
    problem_seed: int = Field(0, ge=0, description="fixes the problem's structure")
    delay_s: float = Field(0.0, ge=0, le=10,
                           description="seconds each environment's evaluation takes (to try "
                                       "parallelism and resume on a cheap domain)")
