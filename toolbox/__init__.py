"""toolbox: learn which actions of a control library to try, and in what order.

The generic learning lives in :mod:`toolbox.conseqopt` (numpy and scikit-learn only);
the two robot domains in :mod:`toolbox.manipulation` and :mod:`toolbox.navigation`.
"""

from toolbox.version import __version__

__all__ = ["__version__", "load"]


def load(folder, method: str | None = None):
    """The planner of a run's saved model (``DIR/model``): see :mod:`toolbox.model`."""
    from toolbox.model import load as _load

    return _load(folder, method)


def __getattr__(name: str):
    if name == "BundleError":  # imported on first use, like load
        from toolbox.bundle.read import BundleError

        return BundleError
    raise AttributeError(f"module 'toolbox' has no attribute {name!r}")
