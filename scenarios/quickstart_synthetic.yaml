# The quickest run: the synthetic grouped problem (no robot), seconds on a laptop.
name: quickstart_synthetic
description: >-
  Synthetic contextual problem: 30 actions in 6 families that fail together; which family
  works depends on the context. ConSeqOpt against the paper's baselines.
random_seed: 7
train: 310
test: 212
slots: 3
domain:
  kind: synthetic
  n_actions: 30
  n_groups: 6
  penalty: 40.0
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression}
  - kind: conseqopt_classifier
    name: ConSeqOpt classification (SVM)
    estimator: {kind: slack_svm, alpha: 0.001, n_epochs: 5}
  - {kind: scp, name: SCP}
  - {kind: sort_first_slot, name: sort by first regressor}
  - {kind: static_greedy, name: static greedy}
  - {kind: success_rate, name: success-rate order}
  - {kind: random_order, name: random order}
  - {kind: reference, name: first action only, action: first_action}
  - {kind: oracle, name: oracle}
evaluation:
  workers: 1
report:
  recordings: 0
