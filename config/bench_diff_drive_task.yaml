# The public MPPI comparison task (MPPI-Generic's benchmark, also run against
# Nav2's MPPI; docs/ground.md, "The MPPI comparison task"): diff_drive_wheels
# with r = L = 1 m, wheel speeds in [-0.35, 0.5], sigma 0.2 each, dt 0.02 s,
# lambda 1, T = 100, one optimizer iteration per update; costs goal distance
# (weight 5, power 1), goal angle (weight 5, power 1) and the obstacles of the
# 11 m x 11 m costmap config/maps/comparison_costmap.yaml (three squares of
# cost 250). Start (1, 1), goal (10, 10) with heading 0.
# Run: build/bin/mppi_bench config/bench_diff_drive_task.yaml --threads 2 --set controller.rollouts=2048
controller: {rollouts: 2048, horizon: 100, dt: 0.02, rate: 50, lambda: 1.0, nu: 1.0, iterations: 1,
             tail_init: zero, control_cost_scale: 0, seed: 1, threads: 0}
dynamics:
  plugin: diff_drive_wheels
  params: {wheel_radius: 1.0, track_width: 1.0, wheel_speed_min: -0.35, wheel_speed_max: 0.5}
sampler: {plugin: gaussian, params: {sigma: [0.2, 0.2]}}
costs:
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, cost_power: 1, threshold_to_consider: 1000.0}}
  - {name: goal_angle, plugin: goal_angle, params: {cost_weight: 5.0, cost_power: 1, threshold_to_consider: 1000.0}}
  - name: obstacles
    plugin: obstacles
    params:
      map_file: maps/comparison_costmap.yaml
      map_values: cost
      use_map: false
      trajectory_weight: 20.0
      inflation_radius: 0.1
      cost_scaling_factor: 1.0
      repulsion_weight: 0.0
      critical_weight: 20.0
      collision_margin_distance: 0.0
      near_goal_distance: 0.5
      consider_footprint: false
      inscribed_radius: 0.0
      circumscribed_radius: 0.226274
      lethal_threshold: 254
mission: {start: [1.0, 1.0, 0.0], goals: [[10.0, 10.0, 0.0, 0.0]], goal_tolerance: 0.25, max_speed: 0.5}
reference: {plugin: goal_sequence, params: {yaw_mode: goal, land: false}}
