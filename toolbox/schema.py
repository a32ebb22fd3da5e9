"""The one strict base model of every scenario section.

``extra="forbid"`` turns a misspelt key into an error instead of a silently dropped value;
``strict=True`` keeps ``yes`` from becoming ``1``; ``frozen=True`` makes a loaded scenario
immutable, so that its hash (the evaluation store's key) cannot drift after loading.
Domain sections (``toolbox/manipulation/config.py``, ``toolbox/navigation/config.py``)
derive from :class:`StrictModel` too.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class StrictModel(BaseModel):
    """Closed, strict and frozen pydantic model."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)
