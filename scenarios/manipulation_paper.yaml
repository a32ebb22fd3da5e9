# The paper's manipulation study: 310 training and 212 test scenes, 30 seeds, N = 1..3.
# Five more seeds (right_15..right_19) are evaluated too but hidden from training: the
# "with new seeds" method lists them without retraining (Algorithm 2's claim).
name: manipulation_paper
description: >-
  ConSeqOpt for CHOMP seed trajectories of a 7-DOF arm reaching over a target on a table
  with walls, cabinets and clutter (310 train / 212 test scenes, 30 seeds, N = 1..3), against
  the straight-line "No Seed", sort-by-first-regressor, static and success-rate orders,
  random order, SCP, extra-trees and cross-validated regressors, and the oracles (best of all
  30, best of everything). Success is certified by one function for every planner.
random_seed: 2012
train: 310
test: 212
slots: 3
new_actions: 5
domain:
  kind: manipulation
  optimizer: {kind: chomp}
  seeds: {n_left: 15, n_right: 20}
  fallback: {enabled: true}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (extra trees), estimator: {kind: extra_trees}}
  - kind: cross_validated
    name: ConSeqOpt regression (cross-validated)
    candidates:
      - {kind: conseqopt_regressor, name: ridge}
      - {kind: conseqopt_regressor, name: extra trees, estimator: {kind: extra_trees}}
      - {kind: conseqopt_regressor, name: gradient boosting, estimator: {kind: gradient_boosting}}
      - {kind: static_greedy, name: static greedy}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification}
  - {kind: scp, name: SCP}
  - {kind: sort_first_slot, name: sort by first regressor}
  - {kind: static_greedy, name: static greedy}
  - {kind: success_rate, name: success-rate order}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: reference, action: rrt_connect, name: RRTConnect fallback}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression with 5 new seeds, predict_with_new_actions: true}
report:
  recordings: 3
  fallback_action: rrt_connect
