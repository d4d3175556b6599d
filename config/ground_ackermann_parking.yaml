# An Ackermann (car-like) robot parks at the end of a dead-end bay facing back out, in a
# map_server map (config/maps/parking_bay.yaml, scripts/make_parking_map.py): the bay is
# 1.6 m wide and the robot's turning circle 1.6 m across plus its body, so the goal pose
# is reached only by reversing (allow_reverse, vx_min < 0). The robot starts in the yard
# facing away from the bay and backs in: about 7 m in reverse, with an S-bend to line up
# with the bay. The global planner's A* path and the Nav2 path critics (path_angle without
# a direction preference, mode 1) give the way; the goal-angle critic acts from anywhere,
# so the robot keeps facing out; the costmap obstacles critic keeps it off the walls.
# Run:  build/bin/mppi_run config/ground_ackermann_parking.yaml --output out/ground_ackermann_parking
# Trials:  build/bin/mppi_run config/ground_ackermann_parking.yaml --trials 20 --jobs 2 --seed 1 --no-plots
controller:
  backend: cpu
  rollouts: 1000
  horizon: 80               # 4 s at dt 0.05
  dt: 0.05
  rate: 20
  lambda: 0.3               # Nav2 temperature: at 1.0 the goal and path scores differ too little between rollouts to move the car
  noise_convention: paper
  control_cost_scale: 0
  tail_init: zero
  visualize_rollouts: 32
  reference_path_capacity: 1024
  seed: 1

dynamics:
  plugin: ackermann
  params: {vx_max: 0.8, vx_min: -0.5, steering: angle, wheelbase: 0.5, min_turning_radius: 0.8, allow_reverse: true,
           acceleration_limits: true, ax_max: 2.0, ax_min: -2.0, steering_rate_max: 1.5}

sampler:
  plugin: gaussian
  params: {sigma: [0.5, 0.4]}

smoother:
  plugin: savitzky_golay
  params: {window: 9, order: 2, mode: history}

costs:
  - {name: constraint, plugin: constraint, params: {cost_weight: 4.0, vx_max: 0.8, vx_min: -0.5}}
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1.4}}
  - {name: goal_angle, plugin: goal_angle, params: {cost_weight: 3.0, threshold_to_consider: 1000.0}}
  - {name: path_align, plugin: path_align, params: {cost_weight: 14.0, offset_from_furthest: 20, threshold_to_consider: 0.5}}
  - {name: path_follow, plugin: path_follow, params: {cost_weight: 5.0, offset_from_furthest: 5, threshold_to_consider: 1.4}}
  - {name: path_angle, plugin: path_angle, params: {cost_weight: 2.0, offset_from_furthest: 4, threshold_to_consider: 0.5, mode: 1}}
  - {name: obstacles, plugin: obstacles, params: {robot_radius: 0.25, inflation_radius: 0.6, cost_scaling_factor: 5.0}}

world:
  plugin: ground_world
  params: {source: map, file: maps/parking_bay.yaml, resolution: 0.1}   # 0.1 m cells (the map's are 0.05 m), as the
                                                                   # other scenarios: the path critics' offsets count path poses, one a cell

map:
  plugin: ground_truth

transport:
  plugin: ground_sim
  params: {vx_max: 0.8, vx_min: -0.5, steering: angle, wheelbase: 0.5, min_turning_radius: 0.8,
           acceleration_limits: true, ax_max: 2.0, ax_min: -2.0, steering_rate_max: 1.5,
           actuator_time_constant: 0.05, delay_mode: fixed, delay: 0.05,
           slip_longitudinal: 0.02, slip_noise: 0.01, slip_lateral_noise: 0.005,
           estimator: odometry, odometry_noise: [0.02, 0.02], localization_rate: 10,
           localization_noise: [0.02, 0.01], localization_gain: 0.3, radius: 0.25}

mission:
  start: [3.0, 2.0, 0]
  start_yaw: 3.14159
  goals: [[10, 3.8, 0, 3.14159]]
  goal_tolerance: 0.3
  yaw_tolerance: 0.3
  max_speed: 0.8
  timeout: 90

reference:
  plugin: global_planner
  params: {algorithm: astar, inflation_radius: 0.6, cost_scaling_factor: 5.0, inscribed_radius: 0.25,
           max_expansions: 200000, stall_time: 5.0, path_capacity: 1024}

run:
  output: out/ground_ackermann_parking
  plots: true
