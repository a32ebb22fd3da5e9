"""``python -m toolbox.view SCENARIO.yaml --scene K``: one environment of a scenario, live.

Builds environment K of the split (default test) exactly as the run does and hands it to
the viewer its domain registers (:mod:`toolbox.registry`): for the arm, the scene, the
library's seeds as end-effector traces, the straight-line seed and the arm at its start, on
http://localhost:7000 (the next free port if taken), until Ctrl-C. For authoring scenarios:
change the YAML, run again, look. Exit status 2 on bad input.
"""

from __future__ import annotations

import sys
import time

from toolbox import cli
from toolbox import registry
from toolbox.domain import HasInfo
from toolbox.scenario.model import ScenarioError
from toolbox.scenario.loading import load_scenario


def main(argv: list[str] | None = None) -> int:
    parser = cli.parser("python -m toolbox.view", __doc__, ["python -m toolbox.view scenarios/quickstart_manipulation.yaml --scene 3"],
                        {0: "shown", 2: cli.BAD_INPUT})
    parser.add_argument("scenario")
    parser.add_argument("--scene", type=int, default=0, help="environment index (default 0)")
    parser.add_argument("--split", choices=("train", "test"), default="test")
    parser.add_argument("--seconds", type=float, default=None,
                        help="serve this long, then exit (default: until Ctrl-C)")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    viewer = registry.entry(scenario.domain.kind).viewer_function()
    if viewer is None:
        viewable = [e.kind for e in registry.entries() if e.viewer is not None]
        print(f"{args.scenario}: the {scenario.domain.kind!r} domain has no live viewer; "
              f"toolbox.view shows {', '.join(viewable) or 'no'} domains", file=sys.stderr)
        return 2
    size = scenario.train if args.split == "train" else scenario.test
    if not 0 <= args.scene < size:
        print(f"--scene must be in [0, {size}) for the {args.split} split; found {args.scene}",
              file=sys.stderr)
        return 2
    from toolbox.evaluation import build_domain, environment_seed

    domain = build_domain(scenario)
    environment = domain.environment(args.split, args.scene,
                                     environment_seed(scenario.random_seed, args.split, args.scene))
    handle = viewer(domain, environment)
    family = environment.info.get("family", "") if isinstance(environment, HasInfo) else ""
    print(f"{args.split} scene {args.scene}{f' ({family})' if family else ''}: {handle.web_url()}  "
          "(Ctrl-C to stop)", flush=True)
    try:
        if args.seconds is not None:
            time.sleep(args.seconds)
        else:
            while True:
                time.sleep(3600)
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
