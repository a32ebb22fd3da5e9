"""The manipulation domain: a 7-DOF arm (iiwa14 kinematics, ``robots/``) reaching a pre-grasp
pose over a target on a cluttered table, with a 30-seed library of initial trajectories for a
local optimizer (numpy CHOMP or Drake's KinematicTrajectoryOptimization).

Entry point: :class:`toolbox.manipulation.domain.ManipulationDomain`; scenario section:
:class:`toolbox.manipulation.config.ManipulationConfig`. This package file imports nothing, so
that loading a scenario does not import Drake.
"""
