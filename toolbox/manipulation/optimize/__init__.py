"""The optimizers run from every seed: numpy CHOMP with its self-collision term, Drake's
kinematic trajectory optimization, and the complete planner behind the list (RRTConnect, the one
file that imports ``ompl``), whose edges the certificate proves.

May import: ``toolbox.manipulation.robot.plant``, ``.scene`` and ``.judge``."""
