# Both 30-seed libraries in one (60 seeds: mbm_panda_paper_seeds' paper-style seeds, then the seeds learned
# from data), with the optimizer and features of mbm_panda_data_library_edges (CHOMP 100
# iterations, 3 samples inside every edge, the whole-seed features); the same 140 test problems. Most failed runs of the other
# scenarios had every waypoint clear and an edge through a shelf board or a cage bar. Needs the
# problems and the robot once:
#   python -m toolbox.datasets fetch motionbenchmaker
name: mbm_panda_both_libraries
description: >-
  A Franka Panda (MotionBenchMaker's model, 7 planned joints, fingers fixed) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  (100 iterations, its obstacle cost also at 3 configurations inside every edge) optimizes 60
  seeds (30 paper-style seeds through a fixed exploration point around the start-goal
  midpoint, and 30 learned from the complete planner's training solutions) on the spherized
  Panda; success is certified on the mesh Panda. ConSeqOpt picks which 1-5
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
  seeds: {n_left: 0, n_right: 0, n_direct: 30, library_file: libraries/mbm_panda_rrt30.json}
  optimizer: {kind: chomp, max_iterations: 100, edge_samples: 3}
  features: {seed_clearance: true}
  fallback: {enabled: false}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (extra trees), estimator: {kind: extra_trees}}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification, estimator: {kind: regression}}
  - kind: cross_validated
    name: cross-validated choice
    candidates:  # chosen on 5 folds of the training problems, refitted on all of them
      - {kind: static_greedy}
      - {kind: conseqopt_regressor, name: extra trees (signed), difference: signed, estimator: {kind: extra_trees, n_estimators: 300}}
      - {kind: sort_first_slot, name: sort first slot (extra trees), estimator: {kind: extra_trees, n_estimators: 300}}
      - {kind: conseqopt_classifier, name: classification (ridge 10), estimator: {kind: regression, regressor: {kind: ridge, alpha: 10}}}
      - {kind: conseqopt_classifier, name: classification (ridge 100), estimator: {kind: regression, regressor: {kind: ridge, alpha: 100}}}
  - {kind: static_greedy, name: static greedy}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: oracle, actions: library, name: oracle (best of 60)}
  - {kind: oracle, name: oracle (best of everything)}
report:
  recordings: 0
