# A differential-drive robot through a seeded random forest of 0.2 trees/m^2, fully
# observable (the controller's map is the ground-truth grid), in the ground simulator
# with its own plant (acceleration limits, actuator lag, slip, odometry). The forest
# takes the run seed (`seed: -1`): every trial seed is another forest. The global
# planner plans an A* path on the inflated map (a pose every cell, as the Nav2 path
# critics expect); the path critics follow it.
# Run:  build/bin/mppi_run config/ground_diff_drive_forest_dense.yaml --output out/ground_diff_drive_forest_dense
# Trials:  build/bin/mppi_run config/ground_diff_drive_forest_dense.yaml --trials 20 --jobs 2 --seed 1 --no-plots
controller:
  backend: cpu
  rollouts: 1000
  horizon: 60               # 3 s at dt 0.05 (Nav2: 56 steps of 0.05 s)
  dt: 0.05
  rate: 20
  lambda: 1.0
  noise_convention: paper
  control_cost_scale: 0
  tail_init: zero
  visualize_rollouts: 32
  reference_path_capacity: 1024
  seed: 1

dynamics:
  plugin: diff_drive
  params: {vx_max: 1.0, vx_min: -0.35, wz_max: 1.9, acceleration_limits: true, ax_max: 3.0, ax_min: -3.0,
           az_max: 3.5}

sampler:
  plugin: gaussian
  params: {sigma: [0.4, 0.9]}

smoother:
  plugin: savitzky_golay
  params: {window: 9, order: 2, mode: history}

costs:
  - {name: constraint, plugin: constraint, params: {cost_weight: 4.0, vx_max: 1.0, vx_min: -0.35, wz_max: 1.9}}
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1.4}}
  - {name: goal_angle, plugin: goal_angle, params: {cost_weight: 3.0, threshold_to_consider: 0.5}}
  - {name: path_align, plugin: path_align, params: {cost_weight: 14.0, offset_from_furthest: 20, threshold_to_consider: 0.5}}
  - {name: path_follow, plugin: path_follow, params: {cost_weight: 5.0, offset_from_furthest: 5, threshold_to_consider: 1.4}}
  - {name: path_angle, plugin: path_angle, params: {cost_weight: 2.0, offset_from_furthest: 4, threshold_to_consider: 0.5}}
  - {name: prefer_forward, plugin: prefer_forward, params: {cost_weight: 5.0, threshold_to_consider: 0.5}}
  - {name: twirling, plugin: twirling, params: {cost_weight: 10.0}}
  - {name: obstacles, plugin: obstacles, params: {robot_radius: 0.3, inflation_radius: 0.7, cost_scaling_factor: 5.0}}

world:
  plugin: ground_world
  params: {source: forest, area: [2, -8, 28, 8], density: 0.2, radius: [0.15, 0.3], min_gap: 0.8, seed: -1,
           keep_out: 1.5, resolution: 0.1}

map:
  plugin: ground_truth

transport:
  plugin: ground_sim
  params: {vx_max: 1.0, vx_min: -0.35, wz_max: 1.9, ax_max: 2.5, ax_min: -2.5, az_max: 3.0,
           actuator_time_constant: 0.05, delay_mode: fixed, delay: 0.05,
           slip_longitudinal: 0.02, slip_noise: 0.01, slip_lateral_noise: 0.005,
           estimator: odometry, odometry_noise: [0.02, 0.02], localization_rate: 10,
           localization_noise: [0.02, 0.01], localization_gain: 0.3, radius: 0.3}

mission:
  start: [0, 0, 0]
  start_yaw: 0
  goals: [[30, 0, 0, 0]]
  goal_tolerance: 0.25
  yaw_tolerance: 0.3
  max_speed: 1.0
  timeout: 120

reference:
  plugin: global_planner
  params: {algorithm: astar, inflation_radius: 0.8, cost_scaling_factor: 5.0, inscribed_radius: 0.3,
           unknown_space: costly, max_expansions: 200000, stall_time: 5.0, path_capacity: 1024}

run:
  output: out/ground_diff_drive_forest_dense
  plots: true
