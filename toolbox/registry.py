"""Domains by kind: one entry per domain, and everything that dispatches on a kind reads it.

An entry names, as ``"module:attribute"`` strings loaded on first use (in the spirit of
gymnasium's ``register(id, entry_point=...)``):

* ``config``: the pydantic model of the scenario's ``domain:`` section (its ``kind`` field is
  ``Literal[kind]``);
* ``domain``: the domain class, built as ``cls(config, random_seed)``;
* ``assets`` (optional): ``assets(domain, context, results) -> list[dict]``, the domain's own
  pictures and recordings for a report (see :class:`toolbox.domain.ReportContext`);
* ``viewer`` (optional): ``viewer(domain, environment) -> handle`` serving one environment
  live; ``handle.web_url()`` is its address and the handle must be kept alive while serving.

Adding a domain is one folder plus one :func:`register` call. An installed package can
register its domains in every process (worker processes too) by naming a module that calls
:func:`register` under the ``toolbox.domains`` entry-point group; it is imported with this
module. The scenario model's
``domain`` union is rebuilt from the registry whenever an entry is added, so a domain
registered at run time (a plug-in, a test) is a valid ``domain.kind`` at once.
"""

from __future__ import annotations

import difflib
import importlib
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

_listeners: list[Callable[[], None]] = []


@dataclass(frozen=True)
class DomainEntry:
    """One registered domain (entry points as ``"module:attribute"`` strings)."""

    kind: str
    config: str
    domain: str
    assets: str | None = None
    viewer: str | None = None
    description: str = ""

    def config_model(self) -> type:
        return load(self.config)

    def domain_class(self) -> type:
        return load(self.domain)

    def assets_function(self) -> Callable | None:
        return None if self.assets is None else load(self.assets)

    def viewer_function(self) -> Callable | None:
        return None if self.viewer is None else load(self.viewer)


_ENTRIES: dict[str, DomainEntry] = {}


def load(entry_point: str) -> Any:
    """The attribute named by ``"package.module:attribute"``."""
    module_name, sep, attribute = entry_point.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"entry point must look like 'package.module:attribute'; found {entry_point!r}")
    obj: Any = importlib.import_module(module_name)
    for part in attribute.split("."):
        obj = getattr(obj, part)
    return obj


def register(kind: str, *, config: str, domain: str, assets: str | None = None,
             viewer: str | None = None, description: str = "", replace: bool = False) -> DomainEntry:
    """Add a domain; raise ``ValueError`` if ``kind`` is taken (unless ``replace``)."""
    if not kind or not kind.replace("_", "").isalnum():
        raise ValueError(f"a domain kind is a word of letters, digits and '_'; found {kind!r}")
    if kind in _ENTRIES and not replace:
        raise ValueError(f"domain kind {kind!r} is already registered ({_ENTRIES[kind].domain})")
    entry = DomainEntry(kind, config, domain, assets, viewer, description)
    model = entry.config_model()
    tag = getattr(model, "model_fields", {}).get("kind")
    if tag is None or typing.get_args(tag.annotation) != (kind,):
        raise ValueError(f"{config}: a domain config model needs a field `kind: Literal[{kind!r}]`")
    _ENTRIES[kind] = entry
    for listener in _listeners:
        listener()
    return entry


def unregister(kind: str) -> None:
    """Remove a domain (tests that register their own)."""
    if _ENTRIES.pop(kind, None) is not None:
        for listener in _listeners:
            listener()


def entry(kind: str) -> DomainEntry:
    """The entry of ``kind``; ``ValueError`` with a did-you-mean for an unknown kind."""
    try:
        return _ENTRIES[kind]
    except KeyError:
        close = difflib.get_close_matches(kind, list(_ENTRIES), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown domain kind {kind!r}{hint}; registered: {', '.join(_ENTRIES)}") from None


def kinds() -> list[str]:
    return list(_ENTRIES)


def entries() -> list[DomainEntry]:
    return list(_ENTRIES.values())


def config_models() -> list[type]:
    return [e.config_model() for e in _ENTRIES.values()]


def on_change(listener: Callable[[], None]) -> None:
    """Call ``listener()`` after every (un)registration (the scenario model rebuilds its union)."""
    _listeners.append(listener)


def build_domain(config, random_seed: int):
    """The domain object for a validated ``domain:`` section (heavy: plants, maps, ...)."""
    return entry(config.kind).domain_class()(config, random_seed)


register("manipulation", config="toolbox.manipulation.config:ManipulationConfig",
         domain="toolbox.manipulation.domain:ManipulationDomain",
         assets="toolbox.manipulation.report.assets:report_assets",
         viewer="toolbox.manipulation.report.recording:serve_environment",
         description="an arm (any URDF or SDFormat) among obstacles (Drake)")
register("navigation", config="toolbox.navigation.config:NavigationConfig",
         domain="toolbox.navigation.domain:NavigationDomain",
         assets="toolbox.navigation.report_assets:report_assets",
         viewer="toolbox.navigation.recording:serve_environment",
         description="a grid rover on terrain cost maps")
register("synthetic", config="toolbox.synthetic.config:SyntheticConfig",
         domain="toolbox.synthetic.domain:SyntheticDomain",
         description="grouped actions that fail together; no robot, seconds")


def _load_plugins() -> None:
    """Import the modules installed packages list under the ``toolbox.domains`` entry points."""
    from importlib.metadata import entry_points

    for plugin in entry_points(group="toolbox.domains"):
        plugin.load()


_load_plugins()
