# An Ackermann (car-like) robot starts in the yard of the parking map
# (config/maps/parking_bay.yaml, scripts/make_parking_map.py) facing INTO the
# dead-end bay and must park at the bay's end facing back out. The bay is 1.6 m
# wide, the car's turning circle 1.6 m across plus its body: it cannot turn in
# the bay, so it turns in the yard and backs in. The global planner's
# Hybrid-A* (arcs of the minimum turning radius, forwards and backwards) plans
# the manoeuvre with its cusps; the path is published one segment at a time
# (enforce_path_inversion, as Nav2's path handler), so the goal critics steer to
# each cusp before the next segment starts; path_angle mode 2 follows the
# direction the path's headings ask for.
# Run:  build/bin/mppi_run config/ground_ackermann_three_point.yaml --output out/ground_ackermann_three_point
# Trials:  build/bin/mppi_run config/ground_ackermann_three_point.yaml --trials 20 --jobs 2 --seed 1 --no-plots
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
  - {name: goal_angle, plugin: goal_angle, params: {cost_weight: 6.0, threshold_to_consider: 1.4}}
  - {name: path_align, plugin: path_align, params: {cost_weight: 14.0, offset_from_furthest: 8, threshold_to_consider: 0.3, use_path_orientations: true}}
  - {name: path_follow, plugin: path_follow, params: {cost_weight: 5.0, offset_from_furthest: 5, threshold_to_consider: 1.4}}
  - {name: path_angle, plugin: path_angle, params: {cost_weight: 2.0, offset_from_furthest: 4, threshold_to_consider: 0.5, mode: 2}}
  - {name: obstacles, plugin: obstacles, params: {robot_radius: 0.25, inflation_radius: 0.6, cost_scaling_factor: 5.0, collision_margin_distance: 0.15}}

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
  start: [3.0, 3.8, 0]
  start_yaw: 0
  goals: [[10, 3.8, 0, 3.14159]]
  goal_tolerance: 0.3
  yaw_tolerance: 0.3
  # The Reference speed limit: below vx_max it scales every velocity bound (Nav2's speed
  # limit), reversing included; above it caps nothing and sets the path critics' lookahead.
  max_speed: 1.0
  timeout: 90

reference:
  plugin: global_planner
  params: {algorithm: hybrid_astar, min_turning_radius: 0.9, allow_reverse: true, reverse_penalty: 2.0,
           change_penalty: 3.0, enforce_path_inversion: true, inversion_xy_tolerance: 0.25,
           inversion_yaw_tolerance: 0.4, inflation_radius: 0.6, cost_scaling_factor: 5.0,
           inscribed_radius: 0.25, max_expansions: 300000, stall_time: 8.0, path_capacity: 1024}

run:
  output: out/ground_ackermann_three_point
  plots: true
