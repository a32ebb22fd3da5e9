"""Robot models of the toolbox, installed as the data package ``toolbox_robots``.

Drake finds them through ``package.xml`` in this folder as ``package://toolbox_robots/...``
(:func:`toolbox.manipulation.robot.add_toolbox_packages`); nothing is downloaded.
"""
