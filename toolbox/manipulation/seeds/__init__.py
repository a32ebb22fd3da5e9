"""The seed library: the actions the learners put in order (the straight line, the posture
and exploration seeds, seeds learned from data), the arm postures, the goal approach.

May import: ``toolbox.manipulation.robot.plant`` and ``toolbox.manipulation.scene``."""
