"""Fitted state that is derived, not saved: see :class:`DerivedOnLoad`."""

from __future__ import annotations


class DerivedOnLoad:
    """A fitted estimator whose fast predict callables are derived from its fitted
    sub-estimators: they are left out of its saved state (pickle, skops) and rebuilt when it is
    loaded, so that a saved model holds scikit-learn estimators and arrays only, which a model
    bundle's allow-list admits and checks. ``_DERIVED`` maps each such attribute to the fitted
    attribute it is built from and the function that builds it (applied per element of a list).
    """

    _DERIVED: dict = {}

    def __getstate__(self):
        state = super().__getstate__()
        return {k: v for k, v in state.items() if k not in self._DERIVED}

    def __setstate__(self, state):
        super().__setstate__(state)
        for name, (source, build) in self._DERIVED.items():
            if name not in self.__dict__ and source in self.__dict__:
                fitted = self.__dict__[source]
                setattr(self, name, [build(e) for e in fitted] if isinstance(fitted, list) else build(fitted))
