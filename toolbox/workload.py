"""What one scenario asks of a machine, bounded as it loads: evaluations, stored numbers,
closed-loop steps and fixed delays.

Every field of a scenario has its own bounds; the products of several fields are bounded here,
from what a 24 GB, 2-core machine holds and a run on it can finish:

* :data:`MAX_EVALUATIONS`: (train + test) environments x the actions evaluated on each;
* :data:`MAX_STORED_NUMBERS`: the numbers those evaluations store (outcomes, per-action
  features, replayable arrays such as a trajectory's waypoints x joints) and the environments'
  own features; and the training matrix of a method that scores actions by their features
  (training environments x actions x features, times the slots for ``aggregate: concat``,
  whose last slot sees the differences to every earlier pick);
* :data:`MAX_CLOSED_LOOP_STEPS`: the steps of a domain's closed-loop runs (test runs at every
  budget, and DAgger's roll-outs);
* :data:`MAX_DELAY_S`: a domain's fixed seconds per environment (the synthetic ``delay_s``);
* :data:`MAX_WORKERS`: the worker processes of a run (:func:`worker_count` reads a command's
  ``--workers``).

A domain's config model says what one environment costs with a ``workload()`` method that
returns a :class:`Workload`; :func:`workload_problem` multiplies it out for a scenario (a
plug-in domain without the method is not bounded here).
"""

from __future__ import annotations

from dataclasses import dataclass

MAX_EVALUATIONS = 20_000_000
"""Evaluations of one run: a run holds about 220 bytes per evaluation as it collects them (300
at the peak; ``benchmarks/evaluation_memory.py``), so 2e7 of them take about 4.4 GB (6 GB at
the peak) of the 24, and at the manipulation domain's ~0.1 s a seed they are 12 days of a
2-core machine."""
MAX_STORED_NUMBERS = 500_000_000
"""Numbers one run stores: 4 GB as float64 in memory (the learners copy their features),
2 GB as float32 in the store."""
MAX_CLOSED_LOOP_STEPS = 10_000_000
"""Steps of one run's closed-loop runs, per policy: the rover's 580 test runs x 3 budgets x
150 steps are 2.6e5 and take about 15 minutes with every policy."""
MAX_DELAY_S = 86_400.0
"""A domain's fixed delay summed over a run's environments: one day."""
MAX_WORKERS = 512
"""Most worker processes of a local pool (``--workers``, ``evaluation.workers``); a pool
starts one only for a task that finds none idle (:mod:`toolbox.parallel`)."""


@dataclass(frozen=True)
class Workload:
    """What one environment of a domain costs, with the keys each figure comes from.

    ``actions``: the most actions evaluated on an environment (library and references);
    ``numbers_per_evaluation``: numbers stored per (environment, action);
    ``numbers_per_environment``: numbers stored per environment (its context features);
    ``features_per_action``: the per-action features F (0: the domain has none, and a method
    that needs them derives them from the context features);
    ``steps_per_run``: the most steps of one closed-loop run (0: no closed loop);
    ``delay_s``: fixed seconds spent per environment. Each ``*_from`` names the scenario keys
    that set the figure, for messages.
    """

    actions: int
    actions_from: str
    numbers_per_evaluation: int
    numbers_from: str
    numbers_per_environment: int = 0
    features_per_action: int = 0
    steps_per_run: int = 0
    steps_from: str = ""
    delay_s: float = 0.0
    delay_from: str = ""


def worker_count(text: str) -> int:
    """A command's ``--workers`` value: an integer in [1, :data:`MAX_WORKERS`] (an argparse
    ``type``; its ``ArgumentTypeError`` names the range)."""
    import argparse

    try:
        workers = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer; found {text!r}") from None
    if not 1 <= workers <= MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"must be in [1, {MAX_WORKERS}]; found {workers}")
    return workers


def workload_problem(scenario) -> str | None:
    """Why ``scenario`` asks more than :data:`MAX_EVALUATIONS`, :data:`MAX_STORED_NUMBERS`,
    :data:`MAX_CLOSED_LOOP_STEPS` or :data:`MAX_DELAY_S` (None when it does not), as
    ``KEY: message`` with the key the message is located at."""
    workload = getattr(scenario.domain, "workload", None)
    if workload is None:
        return None
    w: Workload = workload()
    environments = scenario.train + scenario.test
    counted = f"(train + test = {environments} environments)"
    evaluations = environments * w.actions
    if evaluations > MAX_EVALUATIONS:
        return (f"train: {counted} x {w.actions} actions ({w.actions_from}) = {evaluations:.3g} "
                f"evaluations; at most {MAX_EVALUATIONS:.0e} fit one run on a 24 GB, 2-core "
                "machine: use fewer environments or a smaller library")
    numbers = evaluations * w.numbers_per_evaluation + environments * w.numbers_per_environment
    if numbers > MAX_STORED_NUMBERS:
        return (f"train: {counted} x {w.actions} actions x {w.numbers_per_evaluation} numbers "
                f"each ({w.numbers_from}) = {numbers:.3g} stored numbers; at most "
                f"{MAX_STORED_NUMBERS:.0e} (4 GB of float64) fit a 24 GB machine: use fewer "
                "environments, actions or numbers per action")
    if (problem := _training_matrix_problem(scenario, w)) is not None:
        return problem
    if w.steps_per_run:
        runs = scenario.test * len(scenario.closed_loop_budgets)
        steps = runs * w.steps_per_run
        if steps > MAX_CLOSED_LOOP_STEPS:
            return (f"test: {scenario.test} closed-loop runs x {len(scenario.closed_loop_budgets)} "
                    f"budgets x {w.steps_per_run} steps ({w.steps_from}) = {steps:.3g} steps per "
                    f"policy; at most {MAX_CLOSED_LOOP_STEPS:.0e}: use fewer test runs, budgets "
                    "or steps")
        rollouts = scenario.evaluation.dagger_rounds * scenario.evaluation.dagger_runs
        if rollouts * w.steps_per_run > MAX_CLOSED_LOOP_STEPS:
            return (f"evaluation.dagger_runs: {scenario.evaluation.dagger_rounds} rounds x "
                    f"{scenario.evaluation.dagger_runs} runs x {w.steps_per_run} steps "
                    f"({w.steps_from}) = {rollouts * w.steps_per_run:.3g} steps; at most "
                    f"{MAX_CLOSED_LOOP_STEPS:.0e}: use fewer rounds, runs or steps")
    if w.delay_s * environments > MAX_DELAY_S:
        return (f"train: {counted} x {w.delay_s:g} s ({w.delay_from}) = "
                f"{w.delay_s * environments:.3g} s of delay; at most {MAX_DELAY_S:g} s (a day)")
    return None


def _training_matrix_problem(scenario, w: Workload) -> str | None:
    """The first method (or cross-validated candidate) reading per-action features whose
    features cannot be held: derived from the context features beyond the dataset's own cap
    (``toolbox.dataset.MAX_DERIVED_FEATURES``), or a training matrix at the last slot of more
    than :data:`MAX_STORED_NUMBERS` numbers."""
    methods = [(f"methods.{i}", m) for i, m in enumerate(scenario.methods)] + [
        (f"methods.{i}.candidates.{j}", c) for i, m in enumerate(scenario.methods)
        for j, c in enumerate(getattr(m, "candidates", None) or ())]
    for where, method in methods:
        if not hasattr(method, "max_train_actions"):  # not a method of per-action features
            continue
        if not w.features_per_action:
            from toolbox.dataset import MAX_DERIVED_FEATURES

            x = w.numbers_per_environment
            derived = max(scenario.train, scenario.test) * w.actions ** 2 * (x + 1)
            if derived > MAX_DERIVED_FEATURES:
                return (f"{where}: the domain gives no per-action features (domain.features."
                        f"per_action), and deriving them from its {x} context features for "
                        f"{w.actions} actions would take {derived:.3g} numbers; at most "
                        f"{MAX_DERIVED_FEATURES:.0e}")
            continue
        actions = min(w.actions, method.max_train_actions or w.actions)
        concat = getattr(method, "aggregate", None) == "concat"
        factor = scenario.slots if concat else 2
        numbers = scenario.train * actions * w.features_per_action * factor
        if numbers > MAX_STORED_NUMBERS:
            return (f"{where}: its training matrix is train x actions x features x "
                    f"{'slots (aggregate: concat)' if concat else '2'} = {scenario.train} x {actions} "
                    f"x {w.features_per_action} x {factor} = {numbers:.3g} numbers; at most "
                    f"{MAX_STORED_NUMBERS:.0e}: set max_train_actions"
                    + (", aggregate: min" if concat else "") + " or use fewer training environments")
    return None


__all__ = ["MAX_CLOSED_LOOP_STEPS", "MAX_DELAY_S", "MAX_EVALUATIONS", "MAX_STORED_NUMBERS",
           "MAX_WORKERS", "Workload", "worker_count", "workload_problem"]
