# The rover, small: 128 x 128 maps at 0.5 m, 4 training and 4 test maps, a 961-path library,
# 60 closed-loop test runs at N = 5, 10 and 30.
name: quickstart_navigation
description: >-
  Grid rover on procedural terrain (grass, brush, woods, roads, water, buildings). Every step
  it costs N trajectories of a 961-path library and follows the cheapest; ConSeqOpt picks the
  N from texton histograms around the rover, against Green-Kelly path sets.
random_seed: 11
train: 480            # rover states from training runs (8 per run)
test: 60              # test states, and as many closed-loop runs on held-out maps
slots: 30
domain:
  kind: navigation
  map:
    kind: procedural
    size_cells: 128
    cell_size_m: 0.5
    n_train_maps: 4
    n_test_maps: 4
  features:
    kind: rover_frame
    per_action: true
methods:
  - kind: conseqopt_classifier
    name: ConSeqOpt (SVM)
    estimator: {kind: slack_svm, alpha: 0.001, n_epochs: 5}
  - kind: conseqopt_classifier
    name: ConSeqOpt (ridge reduction)
    estimator: {kind: regression, regressor: {kind: ridge, alpha: 300.0}}
  - kind: conseqopt_regressor
    name: ConSeqOpt regression
    aggregate: min
    max_train_actions: 40
    estimator: {kind: ridge, alpha: 10.0}
  - {kind: static_greedy, name: static greedy}
evaluation:
  closed_loop_slots: [5, 10, 30]
report:
  recordings: 1
