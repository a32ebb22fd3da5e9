# The arm at a table of your own written out in the scenario (domain.obstacles.fixed), with a
# shelf beyond the targets, a wall on the left, a lamp and a crate (an OBJ mesh, as its convex
# hull) on the right, plus procedural clutter near the target.
# The procedural table is off (table.add_box: false): the target stands at table.top_z_m on
# the fixed table. 12 training and 8 test scenes: about a minute on two cores.
name: fixed_table_clutter
description: >-
  A 7-DOF arm (iiwa14) reaches over targets on a table written out in the scenario, with a
  fixed shelf, wall, lamp and mesh crate and 1-4 random clutter boxes per scene. CHOMP optimizes each of 30
  seeds; success is certified on Drake's collision checker.
random_seed: 11
train: 12
test: 8
slots: 3
domain:
  kind: manipulation
  table: {add_box: false, top_z_m: 0.0}
  obstacles:
    families: [{kind: clutter, n_boxes: [1, 4]}]
    fixed:
      - {shape: box, name: table, position_m: [0.72, 0.0, -0.025], size_m: [0.9, 1.4, 0.05]}
      - {shape: box, name: shelf_post_left, position_m: [1.05, 0.45, 0.45], size_m: [0.3, 0.03, 0.9]}
      - {shape: box, name: shelf_post_right, position_m: [1.05, -0.45, 0.45], size_m: [0.3, 0.03, 0.9]}
      - {shape: box, name: shelf_board, position_m: [1.05, 0.0, 0.45], size_m: [0.3, 0.9, 0.02]}
      - shape: box
        name: wall
        position_m: [0.45, 0.62, 0.3]
        size_m: [0.6, 0.04, 0.6]
        rpy_rad: [0.0, 0.0, 0.3]
      - {shape: cylinder, name: lamp, position_m: [0.35, -0.6, 0.3], radius_m: 0.03, length_m: 0.6}
      - {shape: mesh, name: crate, file: meshes/crate.obj, position_m: [0.5, -0.5, 0.0], scale: [0.15, 0.15, 0.2]}
  fallback: {enabled: false}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: static_greedy, name: static greedy}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
report: {recordings: 1}
