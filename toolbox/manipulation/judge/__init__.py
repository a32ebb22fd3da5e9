"""How a trajectory is judged: the certificate that proves every edge collision-free,
sampled collision checks, post-processing (certified shortcuts, blends, TOPPRA timing) and the
execution-time proxy.  The same for every optimizer and planner.

May import: ``toolbox.manipulation.robot.plant`` and ``toolbox.manipulation.scene``."""
