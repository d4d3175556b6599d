# The controller in Nav2's place (docs/dds.md, "Nav2"): what controller_server with Nav2's MPPI
# controller does, on the wire Nav2 uses. Paths come on `plan` (the follow_path action's path
# goes the same way), the costmap on /local_costmap/costmap_raw (nav2_costmap map source), the
# pose through TF (map -> odom -> base_link), commands go out on cmd_vel (TwistStamped here:
# lock-step with mppi_sim needs the stamp; Nav2 Jazzy's default is twist), the speed limit comes
# on speed_limit, the transformed plan, the optimal trajectory and the candidate trajectories go
# out as Nav2's MPPI publishes them. Run with config/nav2_sim.yaml (its header).
controller:
  backend: cpu
  rollouts: 500
  horizon: 40               # 2 s at dt 0.05 (Nav2: time_steps 56, model_dt 0.05)
  dt: 0.05
  rate: 20
  lambda: 1.0               # Nav2: temperature 0.3 with its cost scale
  noise_convention: paper
  control_cost_scale: 0
  tail_init: zero
  visualize_rollouts: 16
  reference_path_capacity: 1024
  state_timeout: 0.5        # no pose (e.g. TF missing) for 0.5 s: the failsafe
  failsafe: nominal         # zero velocity, as controller_server's publishZeroVelocity
  seed: 1

dynamics:
  plugin: diff_drive        # Nav2 motion_model: DiffDrive
  params: {vx_max: 0.8, vx_min: -0.35, wz_max: 1.9, acceleration_limits: true, ax_max: 3.0, ax_min: -3.0,
           az_max: 3.5}

sampler:
  plugin: gaussian
  params: {sigma: [0.4, 0.9]}  # Nav2: vx_std 0.2, wz_std 0.4 (scaled for this noise convention)

smoother:
  plugin: savitzky_golay
  params: {window: 9, order: 2, mode: history}

costs:
  - {name: constraint, plugin: constraint, params: {cost_weight: 4.0, vx_max: 0.8, vx_min: -0.35, wz_max: 1.9}}
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1.4}}
  - {name: goal_angle, plugin: goal_angle, params: {cost_weight: 3.0, threshold_to_consider: 0.5}}
  - {name: path_align, plugin: path_align, params: {cost_weight: 14.0, offset_from_furthest: 20, threshold_to_consider: 0.5}}
  - {name: path_follow, plugin: path_follow, params: {cost_weight: 5.0, offset_from_furthest: 5, threshold_to_consider: 1.4}}
  - {name: path_angle, plugin: path_angle, params: {cost_weight: 2.0, offset_from_furthest: 4, threshold_to_consider: 0.5}}
  - {name: prefer_forward, plugin: prefer_forward, params: {cost_weight: 5.0, threshold_to_consider: 0.5}}
  - {name: obstacles, plugin: obstacles, params: {robot_radius: 0.2, inflation_radius: 0.55, cost_scaling_factor: 10.0}}

map:
  plugin: nav2_costmap
  params: {input: costmap_raw, frame: map, bounds: [0, 0, 8, 4], resolution: 0.05, lethal_cost: 254,
           unknown: free, outside: occupied, wait_for_map: 10, domain_id: 0}

transport:
  plugin: dds
  params: {domain_id: 0, node_name: controller_server, lockstep: true, command_type: twist_stamped,
           frame_id: odom, child_frame_id: base_link, goal_topic: "",
           tf: true, global_frame: map, transform_tolerance: 0.1, path_topic: plan,
           speed_limit_topic: speed_limit, transformed_plan_topic: transformed_global_plan,
           footprint_topic: /local_costmap/published_footprint,
           optimal_path_topic: optimal_trajectory, rollouts_topic: trajectories}

mission:
  start: [1.0, 2.0, 0]
  goals: [[7.0, 2.0, 0]]
  goal_tolerance: 0.25
  max_speed: 0.8
  timeout: 60

reference:
  plugin: path
  params: {lookahead: 1.0}

run:
  output: out/nav2_controller
  plots: false
