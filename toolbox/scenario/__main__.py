"""``python -m toolbox.scenario check FILE... | reference [--readme README.md]``."""

from __future__ import annotations

from toolbox.scenario import loading, reference

USAGE = """\
usage: python -m toolbox.scenario check FILE... | reference [--readme README.md]
  check FILE...   run every check `python -m toolbox.run` makes before it evaluates; print
                  each resolved scenario and its digest (exit 0), or every problem, one
                  located line each, sorted by position (exit 2)
  reference       print the field reference; --readme README.md rewrites the README's copy

examples:
  python -m toolbox.scenario check scenarios/quickstart_manipulation.yaml
  python -m toolbox.scenario check scenarios/*.yaml
  python -m toolbox.scenario reference --readme README.md

exit status:
  0    every file is a scenario a run accepts (or the reference was printed)
  2    a problem: one line each, naming the file, line, column and key"""


def main(argv: list[str] | None = None) -> int:
    """``check FILE...`` or ``reference [--readme README.md]`` (also bare, or just ``--readme``)."""
    import sys


    argv = list(sys.argv[1:] if argv is None else argv)
    if argv in (["-h"], ["--help"]):
        print(USAGE)
        return 0
    command, rest = (argv[0], argv[1:]) if argv[:1] in (["check"], ["reference"]) else ("reference", argv)
    if command == "reference" and (rest == [] or (len(rest) == 2 and rest[0] == "--readme")):
        return reference.main(rest)
    if command == "check" and rest and not any(name.startswith("-") for name in rest):
        return _check(rest)
    print(USAGE, file=sys.stderr)
    return 2


def _check(files: list[str]) -> int:
    """Load and prepare each file as a run would (writing nothing); exit 2 if any has a problem."""
    import sys

    import yaml

    from toolbox import pipeline

    status = 0
    for name in files:
        try:
            scenario = loading.load_scenario(name)
            pipeline.prepare(scenario)
        except loading.ScenarioError as exc:
            print(exc, file=sys.stderr)
            status = 2
            continue
        if len(files) > 1:
            print(f"# {name}")
        print(yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False, allow_unicode=True), end="")
        print(f"# digest: {scenario.digest()}")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
