# The UR5 of MotionBenchMaker in the configuration that solves the most Panda problems
# (scenarios/mbm_panda.yaml), with its own seed library: 30 seeds learned from RRTConnect's
# solutions of its 350 training problems (50 per family), made by one command:
#   python -m toolbox.datasets fetch motionbenchmaker
#   python -m toolbox.manipulation.library scenarios/mbm_ur5.yaml --out scenarios/libraries/mbm_ur5_rrt30.json
#   python -m toolbox.run scenarios/mbm_ur5.yaml
# Every seed enters the goal along the flange's outward axis (+y of wrist_3_link, the last
# planned joint's link: the URDF's tool0 sits 8.23 cm out along it); the robot-independent
# settings are the Panda's: CHOMP's obstacle cost at 3 configurations inside every edge, the
# self-collision term, up to 200 iterations and both stopping rules. Success is certified on
# the UR5's STL collision meshes (converted once to OBJ into the data cache).
name: mbm_ur5
description: >-
  A UR5 with a Robotiq gripper (MotionBenchMaker's model, 6 planned joints) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  (up to 200 iterations, edge samples, a self-collision term, two stopping rules) optimizes 30
  seeds learned from the complete planner's training solutions, each bent to enter the goal
  along the flange's axis, on the spherized UR5; success is certified on the mesh UR5.
  ConSeqOpt, trained on 350 problems, picks which 1-5 seeds to try.
random_seed: 5
train: 350
test: 140
slots: 5
domain:
  kind: manipulation
  robot:
    model: dataset://motionbenchmaker/ur5/ur5.urdf
    packages: {meshes: dataset://motionbenchmaker/ur5/meshes}
    base_link: offset_link          # the URDF's root; it places base_link itself
    tool_frame: null                # the last planned joint's link
    srdf: dataset://motionbenchmaker/ur5/ur5.srdf
    collision_spheres: dataset://motionbenchmaker/ur5/ur5_spherized.urdf
    disable_collisions: [[wrist_2_link, fts_robotside]]
  start_q_rad: [0, -1.5, 1.5, 0, 0, 0]
  scenes: {kind: moveit_problems, problems: dataset://motionbenchmaker/ur5/problems}
  seeds: {n_left: 0, n_right: 0, n_direct: 0, library_file: libraries/mbm_ur5_rrt30.json,
          goal_approach_m: 0.05, goal_approach_axis: [0, 1, 0]}
  optimizer: {kind: chomp, max_iterations: 200, edge_samples: 3, self_collision_weight: 1.0,
              early_stop_ends: true, stall_iterations: 30, stall_improvement: 0.1}
  features: {seed_clearance: true}
  fallback: {enabled: false}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (extra trees), estimator: {kind: extra_trees}}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification, estimator: {kind: regression}}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (auto), estimator: {kind: auto}}
  - {kind: static_greedy, name: static greedy}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
report:
  recordings: 2
