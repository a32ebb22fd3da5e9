# The Franka Panda on MotionBenchMaker with a seed library learned from data: 30 clusters of the
# RRTConnect paths that solved mbm_panda_paper_seeds' training problems (scenarios/libraries/mbm_panda_rrt30.json,
# python -m toolbox.manipulation.data_library); the same 140 test problems, N = 1..5. Needs the problems and the robot once:
#   python -m toolbox.datasets fetch motionbenchmaker
name: mbm_panda_data_library
description: >-
  A Franka Panda (MotionBenchMaker's model, 7 planned joints, fingers fixed) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  optimizes 30 seeds learned from the complete planner's training solutions on
  the spherized Panda; success is certified on the mesh Panda. ConSeqOpt picks which 1-5
  seeds to try.
random_seed: 11
train: 140
test: 140
slots: 5
domain:
  kind: manipulation
  robot:
    model: dataset://motionbenchmaker/panda/panda.urdf
    packages: {meshes: dataset://motionbenchmaker/panda/meshes}
    base_link: panda_link0
    tool_frame: null
    srdf: dataset://motionbenchmaker/panda/panda.srdf
    collision_spheres: dataset://motionbenchmaker/panda/panda_spherized.urdf
  scenes: {kind: moveit_problems}
  seeds: {n_left: 0, n_right: 0, n_direct: 0, library_file: libraries/mbm_panda_rrt30.json}
  optimizer: {kind: chomp, max_iterations: 40}
  fallback: {enabled: false}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (extra trees), estimator: {kind: extra_trees}}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification, estimator: {kind: regression}}
  - {kind: static_greedy, name: static greedy}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
report:
  recordings: 1
