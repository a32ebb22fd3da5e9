# The rover study with the paper's own features: one world-frame texton histogram of the patch
# around the rover (no heading, no goal). Same maps, states and runs as navigation_paper.yaml,
# N = 30 only, the two learners that use context features.
name: navigation_paper_world_textons
description: >-
  ConSeqOpt for the rover with the paper's features (a world-frame texton histogram of the
  patch around the rover), against Green-Kelly, random order and the oracle, N = 30.
random_seed: 2013
train: 2400
test: 580
slots: 30
domain:
  kind: navigation
  map:
    kind: procedural
    size_cells: 256
    cell_size_m: 0.5
    n_train_maps: 8
    n_test_maps: 8
  features:
    kind: paper
methods:
  - kind: conseqopt_classifier
    name: ConSeqOpt (SVM, paper)
    estimator: {kind: slack_svm, alpha: 0.001, n_epochs: 5}
  - kind: conseqopt_classifier
    name: ConSeqOpt (ridge reduction)
    estimator: {kind: regression, regressor: {kind: ridge, alpha: 300.0}}
  - {kind: static_greedy, name: static greedy}
report:
  recordings: 0
