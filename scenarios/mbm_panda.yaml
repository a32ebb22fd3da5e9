# The Franka Panda on MotionBenchMaker, in the configuration that solves the most held-out
# problems: 30 seeds learned from the complete planner's solutions on training problems
# (scenarios/libraries/mbm_panda_rrt30.json, built from the mbm_panda_paper_seeds run), each
# entering the goal along the tool's axis (seeds.goal_approach_m: its second-to-last waypoint
# backs the tool 5 cm out of the goal); CHOMP's obstacle cost also at 3 configurations inside
# every edge, a self-collision term, up to 200 iterations, stopping early by what the goal's own
# clearance allows (early_stop_ends) or once its cost stopped falling (stall_iterations). 350
# training problems (50 per family), 140 test problems (20 per family). What each of these
# settings bought is measured in docs/results/mbm_panda_ablation.md. Needs the problems and the
# robot once:
#   python -m toolbox.datasets fetch motionbenchmaker
name: mbm_panda
description: >-
  A Franka Panda (MotionBenchMaker's model, 7 planned joints, fingers fixed) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  (up to 200 iterations, its obstacle cost also at 3 configurations inside every edge, a
  self-collision term, stopping once as clear as the goal allows or once its cost stops
  falling) optimizes 30 seeds learned from the complete planner's training solutions, each
  bent to enter the goal along the tool's axis, on the spherized Panda; success is certified
  on the mesh Panda. ConSeqOpt, trained on 350 problems, picks which 1-5 seeds to try.
random_seed: 11
train: 350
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
  seeds: {n_left: 0, n_right: 0, n_direct: 0, library_file: libraries/mbm_panda_rrt30.json,
          goal_approach_m: 0.05}
  optimizer: {kind: chomp, max_iterations: 200, edge_samples: 3, self_collision_weight: 1.0,
              early_stop_ends: true, stall_iterations: 30, stall_improvement: 0.1}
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
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
report:
  recordings: 2
