# The rover where context matters at N = 30: 256 x 256 maps (0.5 m cells) cut into regions of
# about 40 m, each in one terrain regime: open procedural terrain, a grid of 1.5 m streets
# through woods every 10 m, a tighter grid of 1 m lanes every 6 m, 6 m lethal blocks with 2.5 m
# corridors, and brush dotted with posts. The best paths differ from regime to regime, so one
# fixed list of 30 leaves room that a list depending on the state can take. Otherwise as
# navigation_paper.yaml: 2400 training states from 300 runs on 8 maps, 580 closed-loop test
# runs on 8 held-out maps at N = 5, 10 and 30, starts and goals 20-40 m apart.
name: navigation_regimes
description: >-
  ConSeqOpt for a rover on terrain of distinct regimes (open fields, street grids through
  woods, corridors between lethal blocks, post fields): every step the rover costs N
  trajectories and follows the cheapest. The paper's learner, ConSeqOpt regression and the
  comparison learners against the best fixed list, Green-Kelly path sets, random order and
  the oracle.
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
    regimes:
      region_size_m: 40.0
      kinds:
        - {kind: open}
        - {kind: streets, ground: woods, street: road, spacing_m: 10.0, width_m: 1.5}
        - {kind: streets, ground: woods, street: road, spacing_m: 6.0, width_m: 1.0}
        - {kind: blocks, ground: grass, block: building, block_m: 6.0, corridor_m: 2.5}
        - {kind: posts, ground: brush, post: building, radius_m: 0.75, spacing_m: 3.5}
  rover:
    min_start_goal_distance_m: 20.0
    max_start_goal_distance_m: 40.0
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
    closed_loop_slots: [30]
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
      Algorithm 1 with online linear SVMs on texton histograms against Green-Kelly path sets,
      580 runs, N = 30 (the paper has no terrain regimes)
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
          On terrain regimes too the paper's learner costs more than Green–Kelly at N = 30; our
          maps, rover and texton set are not the paper's.
      - claim: ConSeqOpt lowers the cost of traversal against Green–Kelly at N = 30
        paper: 9.6% lower cost of traversal over 580 runs (Algorithm 1, SVM)
        ours:
          - {method: ConSeqOpt regression, metric: closed_loop_vs_baseline, n: 30}
          - {method: ConSeqOpt regression, metric: closed_loop_success, n: 30}
          - {method: green_kelly, metric: closed_loop_success, n: 30}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: closed_loop_vs_baseline, n: 30}
            below: 0
        verdict: reproduced
        reason: >-
          With Algorithm 2 (ridge regression on per-path features in the rover's frame), not
          with the paper's learner.
      - claim: "Not in the paper: does the context beat the best fixed list learned from the same data?"
        paper: not measured (the paper compares with Green–Kelly only)
        ours:
          - {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 5}
          - {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 10}
          - {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 30}
          - {method: static greedy, metric: closed_loop_success, n: 30}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: closed_loop_vs_fixed, n: 30}
            below: 0
        verdict: not_comparable
        reason: >-
          The paper has no such baseline. On terrain regimes, where one fixed list of 30 leaves
          room, the learned list beats the fixed list at N = 30 as well as at small N.
