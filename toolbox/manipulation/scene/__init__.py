"""The scene: shapes and obstacles with their signed distances, the broad phase and the
clearance of the arm's spheres, the procedural table scenes and their structure families, fixed
obstacles, scenes from files (SDFormat, model directives, MoveIt planning scenes) and queries.

May import: ``toolbox.manipulation.robot.plant``."""
