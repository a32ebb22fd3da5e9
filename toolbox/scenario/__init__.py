"""Scenario files: the model of a scenario and how a YAML file becomes one.

- :mod:`toolbox.scenario.model`: the frozen :class:`Scenario` and :class:`ScenarioError`;
- :mod:`toolbox.scenario.methods`: the ``methods:`` entries, each building its own estimator;
- :mod:`toolbox.scenario.claims`: the paper's numbers a report puts beside a run's;
- :mod:`toolbox.scenario.schema`: the strict base model and field types every domain's section uses;
- :mod:`toolbox.scenario.reading`: bounded YAML reading (regular files, size, depth, aliases);
- :mod:`toolbox.scenario.loading`: YAML to a validated scenario with located errors
  (``FILE:LINE:COL: key: message``) and did-you-mean;
- :mod:`toolbox.scenario.reference`: the field reference, generated from the models.

``python -m toolbox.scenario check FILE`` validates a file; ``python -m toolbox.scenario reference``
prints the field reference. The names users need (``load_scenario``, ``Scenario``,
``ScenarioError``, ...) are importable from this package; its modules import each other
directly, never this file, so the package has no import circle.
"""

from __future__ import annotations

import importlib
from typing import Any

_FROM_LOADING = ('load_scenario', 'scenario_error', 'scenario_errors')


def __getattr__(name: str) -> Any:
    # The model's and the loader's names, imported on first use (PEP 562): importing one module
    # of the package (``toolbox.scenario.schema`` from a domain's configuration) stays light.
    if name.startswith("__"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = importlib.import_module(f"{__name__}.{'loading' if name in _FROM_LOADING else 'model'}")
    try:
        return getattr(module, name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__() -> list[str]:
    return sorted({*globals(), *_FROM_LOADING, *importlib.import_module(f"{__name__}.model").__all__})
