"""The grid rover on terrain maps: the paper's "Mobile Robot Navigation" case study.

Files by concept: :mod:`~toolbox.navigation.config` (scenario section),
:mod:`~toolbox.navigation.terrain` (procedural maps, PNG loading),
:mod:`~toolbox.navigation.cost_to_go` (8-connected Dijkstra),
:mod:`~toolbox.navigation.library` (path library, vectorized costing),
:mod:`~toolbox.navigation.green_kelly` (max–min dispersion order),
:mod:`~toolbox.navigation.textons` (filter bank, k-means codebook, histograms),
:mod:`~toolbox.navigation.rover` (the closed loop) and
:mod:`~toolbox.navigation.domain` (:class:`NavigationDomain`, the pipeline's view).
"""

from toolbox.navigation.config import NavigationConfig
from toolbox.navigation.domain import BUILTIN_POLICIES, NavigationDomain, RoverState

__all__ = ["BUILTIN_POLICIES", "NavigationConfig", "NavigationDomain", "RoverState"]
