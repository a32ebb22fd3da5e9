"""``python -m toolbox.view SCENARIO.yaml --scene K``: one manipulation scene, live in meshcat.

Builds scene K of the split (default test) exactly as the run does, draws the library's
seeds as end-effector traces (blue), the straight-line seed (orange) and the arm at its
start, and serves it on http://localhost:7000 (the next free port if taken) until Ctrl-C.
For authoring scenarios: change the YAML, run again, look. Exit status 2 on bad input.
"""

from __future__ import annotations

import argparse
import sys
import time

from toolbox.scenario import ScenarioError, load_scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m toolbox.view", description=__doc__.split("\n\n")[0])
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
    if scenario.domain.kind != "manipulation":
        print(f"{args.scenario}: toolbox.view shows manipulation scenes; this scenario's domain "
              f"is {scenario.domain.kind!r}", file=sys.stderr)
        return 2
    size = scenario.train if args.split == "train" else scenario.test
    if not 0 <= args.scene < size:
        print(f"--scene must be in [0, {size}) for the {args.split} split; found {args.scene}",
              file=sys.stderr)
        return 2
    from toolbox.pipeline import build_domain, environment_seed
    from toolbox.report.recording import Episode, serve_episode

    domain = build_domain(scenario)
    scene = domain.environment(args.split, args.scene,
                               environment_seed(scenario.random_seed, args.split, args.scene))
    seeds = domain.seeds(scene)
    episode = Episode(
        scene_sdf=scene.to_sdf(),
        library_paths=[domain.tool_path(s.waypoints) for s in seeds[1:]],
        straight_path=domain.tool_path(seeds[0].waypoints), chosen_paths=[],
        trajectory=seeds[0].waypoints, max_speed_rad_s=domain.config.max_speed_rad_s)
    url = serve_episode(episode)
    print(f"{args.split} scene {args.scene} ({getattr(scene, 'family', '')}): {url}  (Ctrl-C to stop)",
          flush=True)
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
