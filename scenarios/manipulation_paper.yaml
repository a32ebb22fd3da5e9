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
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (extra trees), estimator: {kind: extra_trees}}
  - kind: cross_validated
    name: ConSeqOpt regression (cross-validated)
    candidates:
      - {kind: conseqopt_regressor, name: ridge, estimator: {kind: ridge}}
      - {kind: conseqopt_regressor, name: extra trees, estimator: {kind: extra_trees}}
      - {kind: conseqopt_regressor, name: gradient boosting, estimator: {kind: gradient_boosting}}
      - {kind: static_greedy, name: static greedy}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification, estimator: {kind: regression}}
  - {kind: scp, name: SCP}
  - {kind: sort_first_slot, name: sort by first regressor}
  - {kind: static_greedy, name: static greedy}
  - {kind: success_rate, name: success-rate order}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: reference, action: rrt_connect, name: RRTConnect fallback}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression with 5 new seeds, predict_with_new_actions: true, estimator: {kind: ridge}}
report:
  recordings: 3
  fallback_action: rrt_connect
  paper:  # the paper beside us (toolbox.paper_claims): ours is read from results.json
    source: >-
      Dey, Liu, Hebert, Bagnell: Contextual Sequence Prediction with Application to Control
      Library Optimization (RSS 2012), Sec. V-A and Fig. 3: 310 training and 212 test
      environments, 30 CHOMP seeds, N = 1..3, execution time at 1 rad/s, a failure charged 40 s
    claims:
      - claim: With the straight-line seed (No Seed), CHOMP fails in most scenes
        paper: 162 / 212 failures, mean execution time 33.4 s
        ours:
          - {method: No Seed (straight line), metric: failures, k: 1}
          - {method: No Seed (straight line), metric: best_cost, k: 1}
        verdict: not_comparable
        reason: >-
          A baseline, not a result: our scene families, arm model and CHOMP are our own, built
          so that the straight line fails in most scenes as in the paper, not the paper's scenes.
      - claim: A single ConSeqOpt slot (N = 1, Algorithm 2) fails in fewer scenes and is faster than No Seed
        paper: 79 failures (No Seed 162), 18.2 s (No Seed 33.4 s)
        ours:
          - {method: ConSeqOpt regression, metric: failures, k: 1}
          - {method: ConSeqOpt regression, metric: best_cost, k: 1}
          - {method: ConSeqOpt classification, metric: failures, k: 1}
          - {method: ConSeqOpt classification, metric: best_cost, k: 1}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: failures, k: 1}
            below: {method: No Seed (straight line), metric: failures, k: 1}
          - quantity: {method: ConSeqOpt regression, metric: best_cost, k: 1}
            below: {method: No Seed (straight line), metric: best_cost, k: 1}
        verdict: reproduced
        reason: >-
          Algorithm 2 with a linear (ridge) regressor, as in the paper, beats No Seed on both
          counts at N = 1; Algorithm 1 (cost-sensitive classification) does far better still.
      - claim: At N = 3, ConSeqOpt has 90% fewer failures and 75% less execution time than No Seed
        paper: 16 / 212 failures, 3 s (No Seed 162 / 212, 33.4 s)
        ours:
          - {method: ConSeqOpt regression, metric: failures, k: 3}
          - {method: ConSeqOpt regression, metric: best_cost, k: 3}
          - {method: ConSeqOpt classification, metric: failures, k: 3}
          - {method: ConSeqOpt classification, metric: best_cost, k: 3}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: failures, k: 3}
            below: {method: No Seed (straight line), metric: failures, k: 1}
            factor: 0.1
          - quantity: {method: ConSeqOpt regression, metric: best_cost, k: 3}
            below: {method: No Seed (straight line), metric: best_cost, k: 1}
            factor: 0.25
        verdict: reproduced
        reason: >-
          Both reductions hold for the paper's Algorithm 2 (ridge regression) on our scenes,
          and for Algorithm 1 by a wider margin.
      - claim: Beyond N = 1, listing by marginal benefit (ConSeqOpt) beats sorting the first regressor's scores
        paper: fewer failures and less execution time at N = 2 and 3 (Fig. 3, no figures printed)
        ours:
          - {method: ConSeqOpt regression, metric: failures, k: 3}
          - {method: sort by first regressor, metric: failures, k: 3}
          - {method: ConSeqOpt regression, metric: best_cost, k: 3}
          - {method: sort by first regressor, metric: best_cost, k: 3}
        checks:
          - quantity: {method: ConSeqOpt regression, metric: failures, k: 3}
            below: {method: sort by first regressor, metric: failures, k: 3}
          - quantity: {method: ConSeqOpt regression, metric: best_cost, k: 3}
            below: {method: sort by first regressor, metric: best_cost, k: 3}
        verdict: reproduced
        reason: The same ridge regressors, one list by marginal benefit and one by absolute benefit.
      - claim: "Not in the paper: does the context beat the best fixed list learned from the same data?"
        paper: not measured (the paper compares with No Seed, sorting and random order only)
        ours:
          - {method: ConSeqOpt classification, metric: failures_vs_fixed, k: 1}
          - {method: ConSeqOpt classification, metric: best_cost_vs_fixed, k: 1}
          - {method: ConSeqOpt classification, metric: best_cost_vs_fixed, k: 3}
          - {method: ConSeqOpt regression, metric: best_cost_vs_fixed, k: 3}
        checks:
          - quantity: {method: ConSeqOpt classification, metric: best_cost_vs_fixed, k: 3}
            below: 0
        verdict: not_comparable
        reason: >-
          The paper has no such baseline. Here Algorithm 1 beats the fixed list at every k, by
          far at k = 1; the paper's Algorithm 2 with a ridge regressor does not.
