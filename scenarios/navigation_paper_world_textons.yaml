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
  paper:  # the paper beside us (toolbox.paper_claims): ours is read from results.json
    source: >-
      Dey, Liu, Hebert, Bagnell: Contextual Sequence Prediction with Application to Control
      Library Optimization (RSS 2012), Sec. V-B: Algorithm 1 with online linear SVMs on the
      texton histogram of the patch around the robot (25 textons), against Green-Kelly path
      sets, 580 runs, N = 30
    claims:
      - claim: ConSeqOpt with the paper's learner and features costs less to traverse than Green–Kelly at N = 30
        paper: 9.6% lower cost of traversal over 580 runs
        ours:
          - {method: "ConSeqOpt (SVM, paper)", metric: closed_loop_vs_baseline, n: 30}
          - {method: "ConSeqOpt (SVM, paper)", metric: closed_loop_success, n: 30}
          - {method: green_kelly, metric: closed_loop_success, n: 30}
        checks:
          - quantity: {method: "ConSeqOpt (SVM, paper)", metric: closed_loop_vs_baseline, n: 30}
            below: 0
        verdict: not_reproduced
        reason: >-
          The paper's set-up as closely as we have it (world-frame texton histogram, SVM with
          slack rescaling) loses to Green–Kelly on our procedural maps, which are not Fort Hood.
      - claim: Algorithm 1 on texton features, with another cost-sensitive reduction, beats Green–Kelly at N = 30
        paper: 9.6% lower cost of traversal over 580 runs (with the SVM)
        ours:
          - {method: ConSeqOpt (ridge reduction), metric: closed_loop_vs_baseline, n: 30}
          - {method: ConSeqOpt (ridge reduction), metric: closed_loop_success, n: 30}
        checks:
          - quantity: {method: ConSeqOpt (ridge reduction), metric: closed_loop_vs_baseline, n: 30}
            below: 0
        verdict: not_reproduced
        reason: >-
          A world-frame histogram says little about which path to take from the rover's pose,
          whatever the reduction.
      - claim: "Not in the paper: a fixed list learned from the same data against Green–Kelly"
        paper: not measured (the paper compares with Green–Kelly only)
        ours:
          - {method: static greedy, metric: closed_loop_vs_baseline, n: 30}
          - {method: static greedy, metric: closed_loop_success, n: 30}
        checks:
          - quantity: {method: static greedy, metric: closed_loop_vs_baseline, n: 30}
            below: 0
        verdict: not_comparable
        reason: The paper has no such baseline; without context features a fixed order is the learner to beat.
