"""Scenario section of the synthetic domain (``domain: {kind: synthetic}``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from toolbox.schema import StrictModel


class SyntheticConfig(StrictModel):
    """Groups of actions that fail together; which group works depends on the context."""

    kind: Literal["synthetic"]
    n_actions: int = Field(30, ge=2, le=10_000)
    """Actions in the library; action i belongs to group i % n_groups."""
    n_groups: int = Field(6, ge=1, le=10_000)
    """Groups of actions that fail together; at most n_actions."""
    n_features: int = Field(17, ge=9, le=1000)
    """Dimension of the context features X (at least 9); per-action features always have 17."""
    penalty: float = Field(40.0, gt=0, description="cost of a failed action")
    member_success: float = Field(0.95, ge=0, le=1)
    """Probability that a member of a working group succeeds."""
    score_noise: float = Field(0.7, ge=0)
    """Standard deviation of the noise on the latent group scores: what the features cannot explain."""
    problem_seed: int = Field(0, ge=0, description="fixes the problem's structure")
    delay_s: float = Field(0.0, ge=0, le=10,
                           description="seconds each environment's evaluation takes (to try "
                                       "parallelism and resume on a cheap domain)")
