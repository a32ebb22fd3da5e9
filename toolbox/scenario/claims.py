"""The paper beside a study: the claims of a published paper and the quantities of our
``results.json`` each one is compared with (a scenario's ``report.paper:`` block).

A claim is written by a human, once per study::

    report:
      paper:
        source: Dey et al., Contextual Sequence Prediction (RSS 2012), Sec. V-A and Fig. 3
        claims:
          - claim: ConSeqOpt at N = 3 fails far less often than No Seed
            paper: 16 / 212 failures, 3 s (No Seed 162 / 212, 33.4 s)
            ours:
              - {method: ConSeqOpt classification, metric: failures, k: 3}
              - {method: ConSeqOpt classification, metric: best_cost, k: 3}
            checks:
              - quantity: {method: ConSeqOpt classification, metric: failures, k: 3}
                below: {method: No Seed (straight line), metric: failures, k: 1}
                factor: 0.1   # 90% fewer
            verdict: reproduced
            reason: Algorithm 1 on our own scene families; far fewer failures than the paper's.

The paper's side is text as printed (``paper``); our side is only ever named (``ours``) and
read from ``results.json`` when the report is rendered (:mod:`toolbox.report.paper`).
``checks`` state the claim as inequalities on our quantities (each against a number or a
multiple of another quantity): they decide the verdict when no ``verdict`` is written, and a
written verdict that the numbers do not support is shown with a warning. The block is commentary on a
run, not part of it: it changes neither the scenario's hash nor its evaluation key.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from toolbox.scenario.schema import StrictModel

OFFLINE_METRICS = ("failures", "best_cost", "value", "regret", "cost_with_fallback")
"""Per-slot metrics of ``methods.NAME.slots`` at k (the method's own 95% CI)."""
PAIRED_METRICS = ("failures_vs_fixed", "best_cost_vs_fixed", "value_vs_fixed")
"""The method minus the best fixed list at k, paired per test environment (``versus_fixed_list``)."""
CLOSED_LOOP_METRICS = ("closed_loop_cost", "closed_loop_success", "closed_loop_vs_baseline",
                       "closed_loop_vs_fixed")
"""Closed-loop results at budget n: mean cost per run, success rate (share of runs that reach
the goal), and the paired percent difference against the domain's baseline or the fixed list."""

Metric = Literal["failures", "best_cost", "value", "regret", "cost_with_fallback",
                 "failures_vs_fixed", "best_cost_vs_fixed", "value_vs_fixed",
                 "closed_loop_cost", "closed_loop_success", "closed_loop_vs_baseline",
                 "closed_loop_vs_fixed"]
Verdict = Literal["reproduced", "not_reproduced", "not_comparable"]


class OurQuantity(StrictModel):
    """One number of our results.json, by method, metric and slot k (or closed-loop budget n)."""

    method: str = Field(min_length=1, description="a method's name in this scenario (closed-loop "
                        "metrics: also a built-in policy of the domain, e.g. green_kelly)")
    metric: Metric = Field(description="failures, best_cost, value, regret, cost_with_fallback (at k); "
                           "failures_vs_fixed, best_cost_vs_fixed, value_vs_fixed (paired, at k); "
                           "closed_loop_cost, closed_loop_success, closed_loop_vs_baseline, "
                           "closed_loop_vs_fixed (at n)")
    k: int | None = Field(None, ge=1, le=1000, description="slot: the list's first k actions "
                          "(offline and paired metrics)")
    n: int | None = Field(None, ge=1, le=1000, description="closed-loop budget N (closed_loop_* metrics)")

    @model_validator(mode="after")
    def _slot_or_budget(self):
        closed = self.metric in CLOSED_LOOP_METRICS
        if closed and (self.n is None or self.k is not None):
            raise ValueError(f"{self.metric} is a closed-loop metric: give its budget n (and no k)")
        if not closed and (self.k is None or self.n is not None):
            raise ValueError(f"{self.metric} is read at a slot: give k (and no n)")
        return self


class ClaimCheck(StrictModel):
    """The claim as an inequality: ``quantity`` below (or above) a number or another quantity."""

    quantity: OurQuantity
    below: float | OurQuantity | None = Field(None, description="the claim holds if the "
                                              "quantity's CI lies below this (a number or a quantity's CI)")
    above: float | OurQuantity | None = Field(None, description="the claim holds if the "
                                              "quantity's CI lies above this")
    factor: float = Field(1.0, gt=0, description="scales the quantity compared with (0.1: "
                          "'below a tenth of', i.e. 90% fewer)")

    @model_validator(mode="after")
    def _one_side(self):
        if (self.below is None) == (self.above is None):
            raise ValueError("give exactly one of 'below' and 'above'")
        return self


class PaperClaim(StrictModel):
    """One claim of the paper, its published figure, and the quantities of ours beside it."""

    claim: str = Field(min_length=1, description="what the paper claims, in words")
    paper: str = Field(min_length=1, description="the paper's figure as published (text)")
    ours: list[OurQuantity] = Field(min_length=1, max_length=8,
                                    description="our quantities shown beside it, read from results.json")
    checks: list[ClaimCheck] = Field(default_factory=list, max_length=8, description="the claim "
                                     "as inequalities on our numbers (it holds if every one holds)")
    verdict: Verdict | None = Field(None, description="written by a human (with a reason); "
                                    "default: from the checks")
    reason: str = Field("", description="why, in one plain sentence (no numbers of ours: those "
                        "come from results.json)")

    @model_validator(mode="after")
    def _verdict_has_grounds(self):
        if self.verdict is None and not self.checks:
            raise ValueError("give 'checks' (the verdict follows from them) or a 'verdict' and a 'reason'")
        if self.verdict is not None and not self.reason.strip():
            raise ValueError(f"verdict {self.verdict!r} needs a 'reason'")
        return self

    def quantities(self) -> list[tuple[tuple, OurQuantity]]:
        """Every quantity the claim names, with its key path below the claim."""
        out = [(("ours", i), q) for i, q in enumerate(self.ours)]
        for i, check in enumerate(self.checks):
            out.append((("checks", i, "quantity"), check.quantity))
            for side in ("below", "above"):
                other = getattr(check, side)
                if isinstance(other, OurQuantity):
                    out.append((("checks", i, side), other))
        return out


class PaperComparison(StrictModel):
    """The paper beside this study: where its figures are and the claims compared."""

    source: str = Field(min_length=1, description="the paper and where its figures are printed")
    claims: list[PaperClaim] = Field(min_length=1, max_length=50)
