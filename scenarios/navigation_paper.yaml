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
  paper:  # the paper beside us (toolbox.paper_claims): ours is read from results.json
    source: >-
      Dey, Liu, Hebert, Bagnell: Contextual Sequence Prediction with Application to Control
      Library Optimization (RSS 2012), Sec. V-B: a rover on an overhead map of Fort Hood, TX,
      Algorithm 1 with online linear SVMs (slack rescaling) on 25-texton histograms, against
      Green-Kelly maximum-discrepancy path sets, 580 runs, N = 30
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
          On our procedural maps the paper's learner costs more than Green–Kelly, here with
          rover-frame features and in navigation_paper_world_textons with the paper's own
          world-frame textons; our maps, rover and texton set are not the paper's.
      - claim: ConSeqOpt lowers the cost of traversal against Green–Kelly at N = 30
        paper: 9.6% lower cost of traversal over 580 runs (Algorithm 1, SVM)
        ours:
          - {method: ConSeqOpt regression, metric: closed_loop_vs_baseline, n: 30}
          - {method: ConSeqOpt regression, metric: closed_loop_success, n: 30}
          - {method: ConSeqOpt regression, metric: closed_loop_cost, n: 30}
          - {method: green_kelly, metric: closed_loop_cost, n: 30}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: closed_loop_vs_baseline, n: 30}
            below: 0
        verdict: reproduced
        reason: >-
          With Algorithm 2 (ridge regression on per-path features in the rover's frame), not
          with the paper's learner and features: the claim holds for ConSeqOpt, not for its
          published configuration.
      - claim: "Not in the paper: does the context beat the best fixed list learned from the same data?"
        paper: not measured (the paper compares with Green–Kelly only)
        ours:
          - {method: static greedy, metric: closed_loop_vs_baseline, n: 30}
          - {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 5}
          - {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 10}
          - {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 30}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 5}
            below: 0
        verdict: not_comparable
        reason: >-
          The paper has no such baseline. Here a fixed list also beats Green–Kelly at N = 30,
          and the learned list beats the fixed list at small N, where the context has room.
