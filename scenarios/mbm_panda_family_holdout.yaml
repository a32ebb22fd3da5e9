# Generalization to an unseen scene family: the Panda trains on 120 problems of six (20 each; train: 600 takes them all)
# MotionBenchMaker families and is tested on the 100 of the seventh (cage; every family in turn:
# python benchmarks/family_holdout.py --out DIR); 30 seeds, N = 1..5, OMPL RRTConnect (proven
# edges) measured on the same problems. Needs the problems and the robot once:
#   python -m toolbox.datasets fetch motionbenchmaker
name: mbm_panda_family_holdout_cage
description: >-
  A Franka Panda (MotionBenchMaker's model, 7 planned joints, fingers fixed) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  optimizes 30 seeds (start, a fixed exploration point around the start-goal midpoint, goal) on
  the spherized Panda; success is certified on the mesh Panda. ConSeqOpt picks which 1-5
  seeds to try.
random_seed: 11
train: 120
test: 100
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
  scenes:
    kind: moveit_problems
    train_families: [bookshelf_small, bookshelf_tall, bookshelf_thin, box, table_pick, table_under_pick]
    test_families: [cage]
  seeds: {n_left: 0, n_right: 0, n_direct: 30}
  optimizer: {kind: chomp, max_iterations: 40}
  fallback: {enabled: true}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (extra trees), estimator: {kind: extra_trees}}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification, estimator: {kind: regression}}
  - {kind: static_greedy, name: static greedy}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: reference, action: rrt_connect, name: RRTConnect fallback}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
report:
  recordings: 1  # a Panda recording is about 15 MB
  fallback_action: rrt_connect
