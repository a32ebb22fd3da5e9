# Environments from scene files: an SDFormat table with a shelf, a can and a ball, and a Drake
# model-directive file that welds a table and a wall (parts under scenes/parts/). Every box,
# cylinder and sphere collision in them is an obstacle; the start and goal are given here, for
# all files or per file. 3 training and 2 test environments: a minute or two on two cores.
name: scene_files_quick
description: >-
  A 7-DOF arm (iiwa14) plans between given configurations in scenes read from SDFormat and
  model-directive files. CHOMP optimizes each of 30 seeds; success is certified on Drake's
  collision checker.
random_seed: 3
train: 3
test: 2
slots: 3
domain:
  kind: manipulation
  scenes:
    kind: scene_files
    packages: {toolbox_scenes: scenes}     # the dmd file's package://toolbox_scenes/... URLs
    start_rad: [-0.915, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]    # every entry without its own
    goal_rad: [0.026, 0.666, -0.017, -1.495, 0.008, 0.931, 0.0]
    train:
      - scenes/table_shelf.sdf
      - scenes/table_wall.dmd.yaml
      - file: scenes/table_shelf.sdf
        start_rad: [-0.829, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]
        goal_rad: [0.417, 0.945, 0.0, -0.978, 0.0, 1.168, 0.0]
    test:
      - file: scenes/table_wall.dmd.yaml
        start_rad: [0.986, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]
        goal_rad: [0.0, 0.992, 0.0, -0.89, 0.0, 1.21, 0.0]
      - {file: scenes/table_shelf.sdf, start_rad: [0.986, -0.3, 0.0, -1.9, 0.0, 1.2, 0.0]}
  fallback: {enabled: false}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: static_greedy, name: static greedy}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
report: {recordings: 1}
