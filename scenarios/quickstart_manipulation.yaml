# The arm, small: 40 training and 30 test scenes, 30 seeds each, N = 1..3, report and meshcat
# recordings included.
name: quickstart_manipulation
description: >-
  A 7-DOF arm (iiwa14 kinematics) plans to a pre-grasp pose over a target on a table with
  walls, cabinets and clutter. CHOMP optimizes each of 30 seed trajectories; success is
  judged by a dense Drake collision check. ConSeqOpt picks which 1-3 seeds to try.
random_seed: 7
train: 40
test: 30
slots: 3
domain:
  kind: manipulation
  optimizer: {kind: chomp}
  fallback: {enabled: true}
methods:
  # ConSeqOpt's learners choose their own estimator (ridge or trees) by cross-validation
  - {kind: conseqopt_regressor, name: ConSeqOpt regression}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification}
  - {kind: scp, name: SCP}
  - {kind: sort_first_slot, name: sort by first regressor}
  - {kind: static_greedy, name: static greedy}
  - {kind: success_rate, name: success-rate order}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: reference, action: rrt_connect, name: RRTConnect fallback}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
report:
  recordings: 3
  fallback_action: rrt_connect
