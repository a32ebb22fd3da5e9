# The paper-size rover study at N = 30 with two DAgger-style rounds: each fitted method drives
# the rover from 150 training start/goal pairs, every library path is costed from the states it
# visited, and the method is refitted on its training states plus those. Same maps, training
# states and 580 test runs as navigation_paper.yaml (copy that run's store.sqlite into the
# output folder to reuse its evaluations).
name: navigation_paper_dagger
description: >-
  The rover study of navigation_paper at N = 30, with two DAgger rounds per learned method:
  training also on the states the method itself visits, not only on those of the oracle,
  Green-Kelly and random-order runs.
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
    kind: rover_frame
    per_action: true
methods:
  - kind: conseqopt_classifier
    name: ConSeqOpt (SVM, paper)
    estimator: {kind: slack_svm, alpha: 0.001, n_epochs: 5}
  - kind: conseqopt_regressor
    name: ConSeqOpt regression
    aggregate: min
    max_train_actions: 40
    estimator: {kind: ridge, alpha: 10.0}
  - {kind: static_greedy, name: static greedy}
evaluation:
  closed_loop_slots: [30]
  dagger_rounds: 2
  dagger_runs: 150
report:
  recordings: 1
