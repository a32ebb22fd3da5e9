"""toolbox: learn which actions of a control library to try, and in what order.

The generic learning lives in :mod:`toolbox.conseqopt` (numpy and scikit-learn only);
the two robot domains in :mod:`toolbox.manipulation` and :mod:`toolbox.navigation`.
"""

__version__ = "0.1.0"
