# The paper's rover study: 580 closed-loop test runs between random start and goal points on
# 8 held-out 256 x 256 maps (0.5 m cells), N = 5, 10 and 30 trajectories per step from a
# 961-path library; learners trained on 2400 rover states from 300 runs on 8 training maps.
# The paper's learner (SVM), ConSeqOpt regression and the static list drive the rover at every
# N; the comparison learners (ridge reduction, SCP) at the paper's N = 30.
name: navigation_paper
description: >-
  ConSeqOpt for a rover on cluttered terrain (roads, grass, brush, woods, water, buildings):
  every step the rover costs N trajectories and follows the cheapest. The paper's learner
  (cost-sensitive online SVM with slack rescaling per slot, texton features) and the
  alternatives against Green-Kelly path sets, random order and the oracle.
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
  - kind: conseqopt_classifier
    name: ConSeqOpt (ridge reduction)
    estimator: {kind: regression, regressor: {kind: ridge, alpha: 300.0}}
    closed_loop_slots: [30]  # the comparison learners at the paper's N (the 10-minute budget)
  - kind: conseqopt_regressor
    name: ConSeqOpt regression
    aggregate: min
    max_train_actions: 40
    estimator: {kind: ridge, alpha: 10.0}
  - kind: scp
    name: SCP
    n_rounds: 1
    max_train_actions: 10
    estimator: {kind: ridge, alpha: 10.0}
    closed_loop_slots: [30]
  - {kind: static_greedy, name: static greedy}
evaluation:
  closed_loop_slots: [5, 10, 30]
report:
  recordings: 1
