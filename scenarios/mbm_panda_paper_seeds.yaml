# The Franka Panda on MotionBenchMaker with the paper's seed construction (the ablation's
# starting point; scenarios/mbm_panda.yaml is the configuration that solves the most): 20 problems of every family train and 20 others test
# (train: 350, test: 350 uses all 700); 30 seeds, N = 1..5, OMPL RRTConnect measured beside them. Needs the problems and the robot once:
#   python -m toolbox.datasets fetch motionbenchmaker
name: mbm_panda_paper_seeds
description: >-
  A Franka Panda (MotionBenchMaker's model, 7 planned joints, fingers fixed) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  optimizes 30 seeds (start, a fixed exploration point around the start-goal midpoint, goal) on
  the spherized Panda; success is certified on the mesh Panda. ConSeqOpt picks which 1-5
  seeds to try.
random_seed: 11
train: 140
test: 140
slots: 5
domain:
  kind: manipulation
  robot:
    model: dataset://motionbenchmaker/panda/panda.urdf
    packages: {meshes: dataset://motionbenchmaker/panda/meshes}
    base_link: panda_link0
    tool_frame: null
    srdf: dataset://motionbenchmaker/panda/panda.srdf
    collision_spheres: dataset://motionbenchmaker/panda/panda_spherized.urdf
  scenes: {kind: moveit_problems}
  seeds: {n_left: 0, n_right: 0, n_direct: 30}
  optimizer: {kind: chomp, max_iterations: 40}
  fallback: {enabled: true}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: conseqopt_regressor, name: ConSeqOpt regression (extra trees), estimator: {kind: extra_trees}}
  - {kind: conseqopt_classifier, name: ConSeqOpt classification, estimator: {kind: regression}}
  - {kind: static_greedy, name: static greedy}
  - {kind: random_order, name: random order}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: reference, action: rrt_connect, name: RRTConnect fallback}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
  - {kind: oracle, name: oracle (best of everything)}
report:
  recordings: 1
  fallback_action: rrt_connect
  paper:  # published figures on these problems, beside ours (read from results.json)
    source: >-
      MotionBenchMaker (Chamzas et al., RA-L 2022), Panda problems; VAMP (Thomason, Kingston,
      Kavraki, ICRA 2024) published its RRTConnect on them. Published figures, not measured here.
    claims:
      - claim: VAMP's RRTConnect (SIMD collision checking on spheres) solves nearly every problem in microseconds
        paper: 699 / 700 problems solved, median 99 µs including simplification (Ryzen 9 7950X, one core); published, not measured here
        ours:
          - {method: RRTConnect fallback, metric: failures, k: 1}
          - {method: RRTConnect fallback, metric: best_cost, k: 1}
        verdict: not_comparable
        reason: >-
          A published figure on other hardware with another collision checker (spheres, SIMD);
          ours is OMPL RRTConnect with every motion proven free on the Panda's meshes by Drake,
          under a budget of collision queries, on the test half of the problems.
