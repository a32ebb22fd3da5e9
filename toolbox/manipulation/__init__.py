"""The manipulation domain: an arm (any URDF or SDFormat robot; the shipped default is a
7-DOF iiwa14 in ``robots/``) planning from a start to a goal among obstacles, with a library of
seed trajectories for a local optimizer (numpy CHOMP or Drake's KinematicTrajectoryOptimization)
and a complete planner behind the list.

At the top, the domain as the pipeline sees it: :mod:`~toolbox.manipulation.domain`
(:class:`ManipulationDomain`), :mod:`~toolbox.manipulation.features`,
:mod:`~toolbox.manipulation.config` (:class:`ManipulationConfig`, the scenario section) and
:mod:`~toolbox.manipulation.config_key` (what an evaluation depends on). Below it the rooms,
each importing only the rooms under it:

- ``report``: recordings and report assets;
- ``optimize``: CHOMP, trajectory optimization, the RRTConnect fallback;
- ``judge``: the certificate, sampled checks, post-processing and timing;
- ``seeds``: the library of actions;
- ``scene``: shapes, obstacles, procedural and file scenes, queries;
- ``robot``: the model, its chain and kinematics (the bottom).

This package file imports nothing, so that loading a scenario does not import Drake.
"""
