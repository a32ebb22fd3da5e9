# The Franka Panda on the MotionBenchMaker problems, small: 14 training and 7 test problems
# (the 7 families in turn), 30 seeds, N = 1..3, no RRTConnect fallback (it is the slow part). Needs the problems and the robot once:
#   python -m toolbox.datasets fetch motionbenchmaker
name: mbm_panda_quick
description: >-
  A Franka Panda (MotionBenchMaker's model, 7 planned joints, fingers fixed) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  optimizes 30 seeds (start, a fixed exploration point around the start-goal midpoint, goal) on
  the spherized Panda; success is certified on the mesh Panda. ConSeqOpt picks which 1-3
  seeds to try.
random_seed: 11
train: 14
test: 7
slots: 3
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
  seeds: {n_left: 0, n_right: 0, n_direct: 30}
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
  recordings: 2
