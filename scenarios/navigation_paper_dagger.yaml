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
  paper:  # the paper beside us (toolbox.paper_claims): ours is read from results.json
    source: >-
      Dey, Liu, Hebert, Bagnell: Contextual Sequence Prediction with Application to Control
      Library Optimization (RSS 2012), Sec. V-B: Algorithm 1 with online linear SVMs on texton
      histograms against Green-Kelly path sets, 580 runs, N = 30 (the paper runs no DAgger rounds)
    claims:
      - claim: ConSeqOpt with the paper's learner (online SVM per slot) costs less to traverse than Green–Kelly at N = 30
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
          Two DAgger rounds on the states the SVM itself visits do not bring it below
          Green–Kelly on our maps; our maps, rover and features are not the paper's.
      - claim: ConSeqOpt lowers the cost of traversal against Green–Kelly at N = 30
        paper: 9.6% lower cost of traversal over 580 runs (Algorithm 1, SVM)
        ours:
          - {method: ConSeqOpt regression, metric: closed_loop_vs_baseline, n: 30}
          - {method: ConSeqOpt regression, metric: closed_loop_success, n: 30}
          - {method: static greedy, metric: closed_loop_vs_baseline, n: 30}
          - {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 30}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: closed_loop_vs_baseline, n: 30}
            below: 0
        verdict: reproduced
        reason: >-
          With Algorithm 2 (ridge regression on rover-frame per-path features), not with the
          paper's learner; a fixed list learned from the same data does as well at N = 30.
