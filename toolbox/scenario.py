"""Scenario files: pydantic models, and a loader whose every error names file, line and key.

A scenario is one YAML file::

    name: quickstart_synthetic
    random_seed: 7
    train: 120
    test: 80
    slots: 3
    domain: {kind: synthetic, ...}      # manipulation | navigation | synthetic
    methods:
      - {kind: conseqopt_regressor, name: ConSeqOpt}
      - {kind: sort_first_slot}
    evaluation: {workers: 2}
    report: {recordings: 3}

:func:`load_scenario` returns a frozen :class:`Scenario` or raises :class:`ScenarioError`
whose message starts ``FILE:LINE:COL:`` and names the dotted key path, what was expected,
what was found, and a did-you-mean for a misspelt key or choice.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import re
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import Field, PrivateAttr, ValidationError, model_validator

from toolbox.manipulation.config import ManipulationConfig
from toolbox.navigation.config import NavigationConfig
from toolbox.schema import StrictModel
from toolbox.synthetic.config import SyntheticConfig


class ScenarioError(ValueError):
    """Bad scenario input; the message starts with ``FILE:LINE:COL:``."""


# --- estimators and methods -----------------------------------------------------------------
class RidgeSpec(StrictModel):
    """Ridge regression on standardized features."""

    kind: Literal["ridge"] = "ridge"
    alpha: float = Field(1.0, gt=0)


class ExtraTreesSpec(StrictModel):
    """Extremely randomized trees (nonlinear, robust default for small data)."""

    kind: Literal["extra_trees"] = "extra_trees"
    n_estimators: int = Field(100, ge=1, le=2000)
    min_samples_leaf: int = Field(5, ge=1)
    max_features: float = Field(1.0, gt=0, le=1)


class GradientBoostingSpec(StrictModel):
    """Histogram gradient boosting."""

    kind: Literal["gradient_boosting"] = "gradient_boosting"
    max_iter: int = Field(100, ge=1, le=5000)
    learning_rate: float = Field(0.1, gt=0, le=1)
    max_leaf_nodes: int = Field(15, ge=2)


RegressorSpec = Annotated[Union[RidgeSpec, ExtraTreesSpec, GradientBoostingSpec],
                          Field(discriminator="kind")]


class RegressionReductionSpec(StrictModel):
    """Cost-sensitive classification by one regressor per class (predict the loss)."""

    kind: Literal["regression"] = "regression"
    regressor: RegressorSpec = RidgeSpec()


class SlackSVMSpec(StrictModel):
    """Online linear SVM with slack rescaling (the paper's rover learner)."""

    kind: Literal["slack_svm"] = "slack_svm"
    alpha: float = Field(1e-3, gt=0)
    n_epochs: int = Field(5, ge=1, le=1000)
    eta0: float = Field(0.5, gt=0)


CostSensitiveSpec = Annotated[Union[RegressionReductionSpec, SlackSVMSpec],
                              Field(discriminator="kind")]


class _Method(StrictModel):
    name: str | None = Field(None, min_length=1, max_length=60,
                             description="display name; default: the kind")
    closed_loop_slots: list[int] | None = Field(
        None, min_length=1, description="budgets N at which this method drives a domain's "
        "closed loop (some of evaluation.closed_loop_slots); default: all of them")

    @property
    def display_name(self) -> str:
        return self.name or self.kind  # type: ignore[attr-defined]


class ConSeqOptClassifierMethod(_Method):
    """Algorithm 1: a cost-sensitive classifier per slot on context features X."""

    kind: Literal["conseqopt_classifier"]
    estimator: CostSensitiveSpec = RegressionReductionSpec()


class _RegressionMethod(_Method):
    """A method that scores actions by per-action features (F) with a regressor."""

    estimator: RegressorSpec = RidgeSpec()
    predict_with_new_actions: bool = Field(
        False, description="list from the whole library, including the scenario's `new_actions` "
        "it was not trained on (Algorithm 2's claim)")
    max_train_actions: int | None = Field(
        None, ge=1, description="train on this many actions per environment (at random, the best "
        "always included); for large libraries")


class ConSeqOptRegressorMethod(_RegressionMethod):
    """Algorithm 2: a regressor per slot on per-action features F."""

    kind: Literal["conseqopt_regressor"]
    difference: Literal["abs", "signed"] = "abs"
    aggregate: Literal["concat", "min"] = Field(
        "concat", description="later slots see the differences to every earlier pick (concat, "
        "the paper's) or the distance to the nearest (min, fixed size for long lists)")


class SCPMethod(_RegressionMethod):
    """SCP (Ross et al. 2013): one regressor shared by every slot."""

    kind: Literal["scp"]
    n_rounds: int = Field(3, ge=0, le=50)


class SortFirstSlotMethod(_RegressionMethod):
    """The first slot's regressor scores, sorted (the paper's absolute-benefit baseline)."""

    kind: Literal["sort_first_slot"]


class StaticGreedyMethod(_Method):
    """One list for every environment, greedy on the mean marginal gain (Streeter & Golovin)."""

    kind: Literal["static_greedy"]


class SuccessRateMethod(_Method):
    """Actions by decreasing training success rate / mean benefit."""

    kind: Literal["success_rate"]


class RandomOrderMethod(_Method):
    """A random list per environment."""

    kind: Literal["random_order"]


class OracleMethod(_Method):
    """Greedy on each test environment's true outcomes: the upper bound."""

    kind: Literal["oracle"]


class ReferenceMethod(_Method):
    """Always the domain's reference action (e.g. the straight-line "No Seed")."""

    kind: Literal["reference"]
    action: str = Field(min_length=1)


Method = Annotated[
    Union[ConSeqOptClassifierMethod, ConSeqOptRegressorMethod, SCPMethod, SortFirstSlotMethod,
          StaticGreedyMethod, SuccessRateMethod, RandomOrderMethod, OracleMethod,
          ReferenceMethod],
    Field(discriminator="kind"),
]


# --- objective, evaluation, report ----------------------------------------------------------
class BestCostObjective(StrictModel):
    """The paper's Eq. (1): (N_o - min cost in the list) / N_o."""

    kind: Literal["best_cost"] = "best_cost"
    normalizer: float | None = Field(None, gt=0, description="N_o; default: largest training cost")


class SuccessObjective(StrictModel):
    """1 if any action of the list succeeds."""

    kind: Literal["probability_of_success"] = "probability_of_success"


ObjectiveSpec = Annotated[Union[BestCostObjective, SuccessObjective], Field(discriminator="kind")]


class EvaluationSettings(StrictModel):
    """How the expensive evaluation runs (the CLI's --workers overrides ``workers``)."""

    workers: int | None = Field(None, ge=1, le=512, description="processes; default: all cores")
    closed_loop_slots: list[int] = Field(
        default_factory=list, description="budgets N for a domain's closed-loop runs (e.g. the "
        "rover's [5, 10, 30]); default: just `slots`")
    dagger_rounds: int = Field(
        0, ge=0, le=20, description="DAgger-style rounds for the methods that drive a closed "
        "loop: roll the fitted method out from training start/goal pairs, evaluate the states it "
        "visits, add them to its training data and refit (domains with policy_states: the rover)")
    dagger_runs: int = Field(100, ge=1, le=100_000,
                             description="training start/goal pairs rolled out per DAgger round")


class ReportSettings(StrictModel):
    """What the report contains."""

    recordings: int = Field(3, ge=0, le=50, description="meshcat recordings of test episodes")
    confidence: float = Field(0.95, gt=0.5, lt=1)
    bootstrap_resamples: int = Field(2000, ge=100, le=100_000)
    fallback_action: str | None = Field(
        None, description="a reference action run when a whole list fails (e.g. rrt_connect): "
        "adds the cost with its measured time (compute + its own cost) in place of the penalty")


DomainConfig = Annotated[Union[ManipulationConfig, NavigationConfig, SyntheticConfig],
                         Field(discriminator="kind")]


class Scenario(StrictModel):
    """One run: a domain, split sizes, the methods to compare, and settings."""

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=80,
                      description="names the output folder reports/<name>/")
    description: str = Field("", description="free text shown at the top of the report")
    random_seed: int = Field(ge=0, le=2**32 - 1, description="every environment and learner "
                             "derives its own generator from it (SeedSequence)")
    train: int = Field(ge=1, le=1_000_000, description="training environments")
    test: int = Field(ge=1, le=1_000_000, description="test environments")
    slots: int = Field(ge=1, le=1000, description="the largest N; curves for k = 1..N")
    new_actions: int = Field(0, ge=0, le=10_000, description="the library's last K actions are hidden "
                             "from training; methods with `predict_with_new_actions` may list them")
    objective: ObjectiveSpec = Field(BestCostObjective(), description="what a list is worth")
    domain: DomainConfig = Field(description="the robot domain and its environments")
    methods: list[Method] = Field(min_length=1, description="methods to compare (the oracle is "
                                  "always added for the gap)")
    evaluation: EvaluationSettings = EvaluationSettings()
    report: ReportSettings = ReportSettings()

    _source: Path | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _unique_method_names(self):
        seen: dict[str, int] = {}
        for i, method in enumerate(self.methods):
            if method.display_name in seen:
                raise ValueError(
                    f"methods.{i}.name: duplicate method name {method.display_name!r} (also "
                    f"methods.{seen[method.display_name]}); give each method a distinct 'name'"
                )
            seen[method.display_name] = i
        return self

    @model_validator(mode="after")
    def _closed_loop_slots_within_slots(self):
        for i, n in enumerate(self.evaluation.closed_loop_slots):
            if not 1 <= n <= self.slots:
                raise ValueError(f"evaluation.closed_loop_slots.{i}: must be in [1, slots={self.slots}]; "
                                 f"found {n}")
        budgets = self.closed_loop_budgets
        for i, method in enumerate(self.methods):
            for j, n in enumerate(method.closed_loop_slots or []):
                if n not in budgets:
                    raise ValueError(f"methods.{i}.closed_loop_slots.{j}: must be one of the "
                                     f"closed-loop budgets {budgets}; found {n}")
        return self

    @property
    def closed_loop_budgets(self) -> list[int]:
        """The budgets N of a domain's closed-loop runs (``slots`` unless the scenario lists some)."""
        return sorted(set(self.evaluation.closed_loop_slots) or {self.slots})

    @property
    def source(self) -> Path | None:
        """The file this scenario was loaded from."""
        return self._source

    def digest(self) -> str:
        """SHA-256 of the canonical JSON of the whole scenario."""
        return _digest(self.model_dump(mode="json"))


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


# --- loading --------------------------------------------------------------------------------
class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys instead of keeping the last one."""

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, yaml.Node] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                first = seen[key].start_mark
                raise yaml.constructor.ConstructorError(
                    None, None,
                    f"duplicate key {key!r} (first defined at line {first.line + 1})",
                    key_node.start_mark,
                )
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def load_scenario(path) -> Scenario:
    """Load and validate a scenario file; raise :class:`ScenarioError` on any bad input."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}:1:1: scenario file not found") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}:1:1: cannot read scenario file ({exc})") from None
    try:
        root = yaml.compose(text, Loader=_UniqueKeyLoader)
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        if not problem.startswith("duplicate key"):
            problem = f"YAML syntax error: {problem}"
        raise ScenarioError(f"{path}:{line}:{col}: {problem}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}:1:1: YAML error: {exc}") from None
    if data is None:
        raise ScenarioError(f"{path}:1:1: the scenario file is empty; expected a mapping of "
                            f"keys such as {', '.join(list(Scenario.model_fields)[:6])}")
    if not isinstance(data, dict):
        mark = root.start_mark
        raise ScenarioError(f"{path}:{mark.line + 1}:{mark.column + 1}: the top level must be a "
                            f"mapping of keys; found {type(data).__name__}")
    try:
        payload = json.dumps(data, default=str)
        scenario = Scenario.model_validate_json(payload, context={"base_dir": str(path.parent)})
    except ValidationError as exc:
        errors = exc.errors()
        more = f" (+{len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})" if len(errors) > 1 else ""
        raise ScenarioError(_format_error(path, root, errors[0]) + more) from None
    except TypeError as exc:  # e.g. a non-string mapping key
        raise ScenarioError(f"{path}:1:1: unsupported YAML content ({exc})") from None
    scenario._source = path
    return scenario


def scenario_error(scenario: Scenario, loc: tuple, message: str) -> ScenarioError:
    """A :class:`ScenarioError` pointing at ``loc`` of the file ``scenario`` came from.

    For checks that need more than the file, e.g. ``slots`` larger than the domain's library.
    """
    path = scenario.source
    if path is None:
        return ScenarioError(f"<scenario>:1:1: {'.'.join(map(str, loc))}: {message}")
    root = yaml.compose(path.read_text(encoding="utf-8"), Loader=_UniqueKeyLoader)
    node, keys, _ = _locate(root, loc)
    mark = node.start_mark
    return ScenarioError(f"{path}:{mark.line + 1}:{mark.column + 1}: {'.'.join(keys)}: {message}")


def _locate(root: yaml.Node, loc: tuple) -> tuple[yaml.Node, list[str], bool]:
    """Deepest YAML node along pydantic's ``loc``; the YAML key path; whether all matched."""
    node, keys, complete = root, [], True
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            match = next(((k, v) for k, v in node.value if k.value == str(part)), None)
            if match is None:
                if part in _union_tags():  # a discriminated union's tag in the loc
                    continue
                complete = False
                keys.append(str(part))
                break
            keys.append(str(part))
            node = match[1]
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int):
            if part >= len(node.value):
                complete = False
                break
            keys.append(str(part))
            node = node.value[part]
        elif part in _union_tags():
            continue
        else:
            complete = False
            keys.append(str(part))
            break
    return node, keys, complete


def _key_node(root: yaml.Node, loc: tuple) -> yaml.Node | None:
    """The key node of the last element of ``loc`` (for an unknown key)."""
    parent, _, _ = _locate(root, loc[:-1])
    if isinstance(parent, yaml.MappingNode):
        for k, _ in parent.value:
            if k.value == str(loc[-1]):
                return k
    return None


def _format_error(path: Path, root: yaml.Node, error: dict) -> str:
    loc = tuple(error.get("loc", ()))
    kind = error.get("type", "")
    node, keys, complete = _locate(root, loc)
    if kind == "extra_forbidden":
        key_node = _key_node(root, loc)
        node = key_node or node
        allowed = _allowed_keys(loc[:-1])
        hint = _did_you_mean(str(loc[-1]), allowed)
        where = _position(path, node)
        choices = f"; allowed keys: {', '.join(allowed)}" if allowed and not hint else ""
        return f"{where}: {'.'.join(keys)}: unknown key{hint}{choices}"
    where = _position(path, node)
    dotted = ".".join(keys) or "<top level>"
    if kind == "missing":
        return f"{where}: {dotted}: required key is missing"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        if complete and isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if k.value == "kind"), node)
            where = _position(path, node)
        ctx = error.get("ctx", {})
        expected = [t.strip(" '\"") for t in str(ctx.get("expected_tags", "")).split(",")]
        expected = [t for t in expected if t]
        found = ctx.get("tag")
        if kind == "union_tag_not_found":
            return (f"{where}: {dotted}: missing 'kind' (one of {', '.join(expected)})")
        hint = _did_you_mean(str(found), expected)
        return (f"{where}: {dotted}.kind: unknown kind {found!r}{hint}; expected one of "
                f"{', '.join(expected)}")
    found = error.get("input")
    message = error.get("msg", "invalid value")
    message = re.sub(r"^Value error, ", "", message)
    hint = ""
    if isinstance(found, bool) and ("integer" in message or "number" in message or "string" in message):
        hint = " (YAML reads yes/no/on/off/true/false as booleans)"
    if isinstance(found, (dict, list)):
        found_text = type(found).__name__
    else:
        found_text = repr(found)
    if kind == "literal_error":
        expected = re.findall(r"'([^']*)'", message)
        hint = _did_you_mean(str(found), expected) + hint
    return f"{where}: {dotted}: {message}; found {found_text}{hint}"


def _position(path: Path, node: yaml.Node) -> str:
    mark = node.start_mark
    return f"{path}:{mark.line + 1}:{mark.column + 1}"


def _did_you_mean(word: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


# --- walking the models along a loc (for did-you-mean) --------------------------------------
def _union_members(annotation) -> list:
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _union_members(typing.get_args(annotation)[0])
    if origin in (Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in _union_members(a)]
    return [annotation]


def _tag_of(model) -> str | None:
    field = getattr(model, "model_fields", {}).get("kind")
    if field is None:
        return None
    args = typing.get_args(field.annotation)
    return str(args[0]) if args else None


def _iter_models(annotation):
    for member in _union_members(annotation):
        if _is_model(member):
            yield member
        for arg in typing.get_args(member):
            yield from _iter_models(arg)


_TAGS: set[str] | None = None


def _union_tags() -> set[str]:
    """Every ``kind`` tag of every model reachable from :class:`Scenario`."""
    global _TAGS
    if _TAGS is None:
        tags, stack, seen = set(), [Scenario], set()
        while stack:
            model = stack.pop()
            if model in seen:
                continue
            seen.add(model)
            tag = _tag_of(model)
            if tag:
                tags.add(tag)
            for field in model.model_fields.values():
                stack.extend(_iter_models(field.annotation))
        _TAGS = tags
    return _TAGS


def _is_model(obj) -> bool:
    return isinstance(obj, type) and issubclass(obj, StrictModel)


def _allowed_keys(loc: tuple) -> list[str]:
    """Field names of the model at ``loc`` (following union tags and list indices)."""
    candidates: list = [Scenario]
    for part in loc:
        tagged = [c for c in candidates if _is_model(c) and _tag_of(c) == part]
        if tagged:  # pydantic puts a discriminated union's tag into the loc
            candidates = tagged
            continue
        following: list = []
        for cand in candidates:
            if _is_model(cand) and part in cand.model_fields:
                following += _union_members(cand.model_fields[part].annotation)
            elif typing.get_origin(cand) in (list, tuple) and isinstance(part, int):
                following += [m for a in typing.get_args(cand)[:1] for m in _union_members(a)]
        candidates = following
    keys: list[str] = []
    for cand in candidates:
        if _is_model(cand):
            keys.extend(k for k in cand.model_fields if k not in keys)
    return keys


# --- the field reference (README) -----------------------------------------------------------
def _type_text(annotation) -> str:
    members = _union_members(annotation)
    parts = []
    for m in members:
        if _is_model(m):
            tag = _tag_of(m)
            parts.append(f"`{m.__name__}`" + (f" (kind `{tag}`)" if tag else ""))
        elif m is type(None):
            parts.append("null")
        elif typing.get_origin(m) is Literal:
            parts.append(" \\| ".join(f"`{a}`" for a in typing.get_args(m)))
        elif typing.get_origin(m) in (list, tuple):
            parts.append(f"list of {' / '.join(_type_text(a) for a in typing.get_args(m)[:1] if a is not Ellipsis)}")
        else:
            parts.append(getattr(m, "__name__", str(m)).replace("typing.", ""))
    return " or ".join(parts)


def _constraints(field) -> str:
    out = []
    for meta in field.metadata:
        for name, symbol in (("ge", "≥"), ("gt", ">"), ("le", "≤"), ("lt", "<"),
                             ("min_length", "min length"), ("max_length", "max length"),
                             ("pattern", "pattern")):
            value = getattr(meta, name, None)
            if value is not None:
                out.append(f"{symbol} {value}")
    return ", ".join(out)


def reference_markdown() -> str:
    """Markdown tables of every scenario model and field, generated from the models."""
    order, stack, seen = [], [Scenario], set()
    while stack:
        model = stack.pop(0)
        if model in seen:
            continue
        seen.add(model)
        order.append(model)
        for field in model.model_fields.values():
            stack.extend(m for m in _iter_models(field.annotation) if m not in seen)
    lines = []
    for model in order:
        doc = (model.__doc__ or "").strip().splitlines()[0] if model.__doc__ else ""
        lines += [f"#### `{model.__name__}`", "", doc, "",
                  "| key | type | default | constraints | meaning |", "|---|---|---|---|---|"]
        for name, field in model.model_fields.items():
            default = "required" if field.is_required() else (
                "…" if _is_model(type(field.default)) else f"`{json.dumps(field.default, default=str)}`")
            desc = (field.description or "").replace("|", "\\|")
            lines.append(f"| `{name}` | {_type_text(field.annotation)} | {default} | "
                         f"{_constraints(field)} | {desc} |")
        lines.append("")
    return "\n".join(lines)


README_MARKERS = ("<!-- reference:start -->", "<!-- reference:end -->")


def readme_with_reference(text: str) -> str:
    """``text`` (the README) with the block between the reference markers regenerated."""
    start, end = README_MARKERS
    head, _, rest = text.partition(start)
    _, _, tail = rest.partition(end)
    return f"{head}{start}\n{reference_markdown()}\n{end}{tail}"


if __name__ == "__main__":
    import sys

    if sys.argv[1:2] == ["--readme"] and len(sys.argv) == 3:
        readme = Path(sys.argv[2])
        readme.write_text(readme_with_reference(readme.read_text(encoding="utf-8")), encoding="utf-8")
    else:
        print(reference_markdown())
