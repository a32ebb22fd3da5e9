"""What the arm shows in a report: meshcat recordings of episodes and queries, the domain's
report assets.

May import: every room of ``toolbox.manipulation`` but the domain (``robot``, ``scene``,
``seeds``, ``judge``, ``optimize``)."""
