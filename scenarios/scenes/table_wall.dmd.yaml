# Drake model directives: the table of parts/table.sdf and a wall running away from the robot
# base at an azimuth of 0.5 rad, between a start with the hand to the left and a target ahead.
# The scenario names the folder of this file as the package toolbox_scenes.
directives:
- add_model:
    name: table
    file: package://toolbox_scenes/parts/table.sdf
- add_weld:
    parent: world
    child: table::top
    X_PC:
      translation: [0.72, 0.0, -0.025]
- add_model:
    name: wall
    file: package://toolbox_scenes/parts/wall.sdf
- add_weld:
    parent: world
    child: wall::wall
    X_PC:
      translation: [0.53, 0.29, 0.45]
      rotation: !Rpy { deg: [0.0, 0.0, 28.6] }
