# The MPPI comparison task in closed loop (docs/ground.md, "The MPPI comparison
# task"): the pipeline of config/bench_diff_drive_task.yaml driving the
# diff_drive_wheels model in the model_sim transport from (1, 1) to (10, 10)
# with heading 0, around the three cost-250 squares of
# config/maps/comparison_costmap.yaml. Closed-loop settings that differ from
# the benchmark's (docs/ground.md says why): the goal terms weigh T = 100 times
# the Nav2 mean (weight 100: the per-step sums of MPPI-Generic's cost), the
# heading term acts within 0.3 m of the goal (always on, the goal's heading 0
# holds the robot on the x axis), the last control is repeated after the shift.
# Run: build/bin/mppi_run config/ground_diff_drive_task.yaml
controller: {rollouts: 1024, horizon: 100, dt: 0.02, rate: 50, lambda: 1.0, nu: 1.0, iterations: 1,
             tail_init: repeat, control_cost_scale: 0, seed: 1, threads: 0, failsafe: nominal}
dynamics:
  plugin: diff_drive_wheels
  params: {wheel_radius: 1.0, track_width: 1.0, wheel_speed_min: -0.35, wheel_speed_max: 0.5}
sampler: {plugin: gaussian, params: {sigma: [0.2, 0.2]}}
costs:
  - {name: goal, plugin: goal, weight: 100, params: {cost_weight: 5.0, cost_power: 1, threshold_to_consider: 1000.0}}
  - {name: goal_angle, plugin: goal_angle, weight: 100, params: {cost_weight: 5.0, cost_power: 1, threshold_to_consider: 0.3}}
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
transport: {plugin: model_sim, params: {delay: 0.0}}
mission: {start: [1.0, 1.0, 0.0], goals: [[10.0, 10.0, 0.0, 0.0]], goal_tolerance: 0.35, yaw_tolerance: 0.3,
          max_speed: 0.5, timeout: 120}
reference: {plugin: goal_sequence, params: {yaw_mode: goal, land: false}}
run: {output: out/ground_diff_drive_task, plots: false}
