"""The grid rover on terrain maps: the paper's "Mobile Robot Navigation" case study.

Files by concept: :mod:`~toolbox.navigation.config` (scenario section),
:mod:`~toolbox.navigation.terrain` (procedural maps, PNG loading),
:mod:`~toolbox.navigation.cost_to_go` (8-connected Dijkstra),
:mod:`~toolbox.navigation.library` (path library, vectorized costing),
:mod:`~toolbox.navigation.green_kelly` (max–min dispersion order),
:mod:`~toolbox.navigation.textons` (filter bank, k-means codebook, histograms),
:mod:`~toolbox.navigation.rover` (one rover run), :mod:`~toolbox.navigation.maps` (the
maps of the splits, goal fields, start/goal placement), :mod:`~toolbox.navigation.driving`
(choosers, closed-loop runs of several policies), :mod:`~toolbox.navigation.domain`
(:class:`NavigationDomain`, the pipeline's view) and, for the report,
:mod:`~toolbox.navigation.pictures`, :mod:`~toolbox.navigation.recording` (a meshcat replay)
and :mod:`~toolbox.navigation.report_assets`.

Entry point: :class:`toolbox.navigation.domain.NavigationDomain`; scenario section:
:class:`toolbox.navigation.config.NavigationConfig`. This package file imports nothing, so
that loading a scenario does not import the domain (scipy, scikit-image, the map code).
"""
