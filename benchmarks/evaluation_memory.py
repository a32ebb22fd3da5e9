"""Memory one evaluation holds while a run collects its environments: the figure behind
``toolbox.workload.MAX_EVALUATIONS``.

    python benchmarks/evaluation_memory.py                      # 300 environments x 1001 actions
    python benchmarks/evaluation_memory.py --environments 600 --actions 2000

Collects a synthetic scenario in process (the cheapest domain: what is left is the run's own
bookkeeping of outcomes, statuses and 17 per-action features) into a store in a temporary
folder, and prints the bytes traced per evaluation (``tracemalloc``): held once collected, and
at the peak.
"""

from __future__ import annotations

import argparse
import tempfile
import tracemalloc
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--environments", type=int, default=300)
    parser.add_argument("--actions", type=int, default=1000)
    args = parser.parse_args()

    from toolbox import pipeline
    from toolbox.evaluation import evaluation_key
    from toolbox.parallel import InProcessExecutor
    from toolbox.scenario import Scenario
    from toolbox.store import Store

    train = args.environments * 2 // 3
    scenario = Scenario.model_validate({
        "name": "memory", "random_seed": 1, "train": train, "test": args.environments - train,
        "slots": 3, "domain": {"kind": "synthetic", "n_actions": args.actions, "n_groups": 10},
        "methods": [{"kind": "static_greedy"}]})
    domain = pipeline.prepare(scenario)
    n = args.environments * (args.actions + 1)
    with tempfile.TemporaryDirectory() as folder:
        tracemalloc.start()
        with Store(Path(folder) / "store.sqlite") as store:
            datasets = pipeline.collect(scenario, domain, store, evaluation_key(scenario, domain),
                                        InProcessExecutor(), False, False)[0]
        held, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    assert sum(d.n for d in datasets.values()) == args.environments
    print(f"{n} evaluations: {held / n:.0f} bytes each held, {peak / n:.0f} at the peak")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
