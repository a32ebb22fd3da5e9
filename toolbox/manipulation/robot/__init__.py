"""The robot: its model file read into Drake (packages, planned joints, limits, tool frame),
the kinematic chain and its numpy kinematics, the collision spheres, the SRDF's disabled pairs,
the diagram of robot and scene, and the guard that bounds a Drake solve.

May import: nothing else of ``toolbox.manipulation`` (the bottom room)."""
