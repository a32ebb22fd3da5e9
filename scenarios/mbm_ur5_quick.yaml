# The UR5 on the MotionBenchMaker problems, certified on its STL collision meshes (converted
# once to OBJ into the data cache), small: 7 training and 7 test problems (the 7 families in
# turn), 30 seeds, N = 1..3, no RRTConnect fallback. A smoke run: far too few problems to learn
# from. Needs the problems and the robot once:
#   python -m toolbox.datasets fetch motionbenchmaker
name: mbm_ur5_quick
description: >-
  A UR5 with a Robotiq gripper (MotionBenchMaker's model, 6 planned joints) plans from the
  benchmark's start to its joint-space goal among the benchmark's boxes and cylinders. CHOMP
  optimizes 30 seeds on the spherized UR5; success is certified on the mesh UR5 (its STL
  collision meshes, converted to OBJ). ConSeqOpt picks which 1-3 seeds to try.
random_seed: 5
train: 7
test: 7
slots: 3
domain:
  kind: manipulation
  robot:
    model: dataset://motionbenchmaker/ur5/ur5.urdf
    packages: {meshes: dataset://motionbenchmaker/ur5/meshes}
    base_link: offset_link          # the URDF's root; it places base_link itself
    tool_frame: null                # the last planned joint's link
    srdf: dataset://motionbenchmaker/ur5/ur5.srdf
    collision_spheres: dataset://motionbenchmaker/ur5/ur5_spherized.urdf
    disable_collisions: [[wrist_2_link, fts_robotside]]
  start_q_rad: [0, -1.5, 1.5, 0, 0, 0]
  scenes: {kind: moveit_problems, problems: dataset://motionbenchmaker/ur5/problems}
  seeds: {n_left: 0, n_right: 0, n_direct: 30}
  optimizer: {kind: chomp, max_iterations: 40}
  fallback: {enabled: false}
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt regression, estimator: {kind: ridge}}
  - {kind: static_greedy, name: static greedy}
  - {kind: reference, action: straight_line, name: No Seed (straight line)}
  - {kind: oracle, actions: library, name: oracle (best of 30)}
report: {recordings: 1}
