# mppi_sim as the Nav2 side of a ground robot (docs/dds.md, "Nav2"): a differential-drive
# robot in the room of maps/nav2_room.yaml. With --nav2 mppi_sim publishes TF (map -> odom ->
# base_link), the odometry in odom, the costmap (--nav2-map) and the path on `plan` (A* from the
# mission's start to its goal), and takes TwistStamped commands on cmd_vel:
#   build/bin/mppi_sim config/nav2_sim.yaml --nav2 --nav2-map config/maps/nav2_room.yaml \
#       --map-odom 0.5 -0.25 0.1 --domain 9 &
#   build/bin/mppi_run config/nav2_controller.yaml --set transport.params.domain_id=9 \
#       --set map.params.domain_id=9
# Only the controller's rate is read from `controller` (mppi_sim builds no optimizer).
controller:
  rollouts: 500
  horizon: 40
  dt: 0.05
  rate: 20
  seed: 1

dynamics:
  plugin: diff_drive
  params: {vx_max: 0.8, vx_min: -0.35, wz_max: 1.9, acceleration_limits: true, ax_max: 3.0, ax_min: -3.0, az_max: 3.5}

sampler:
  plugin: gaussian
  params: {sigma: [0.4, 0.9]}

costs:  # not evaluated (mppi_sim builds no optimizer); the pipeline needs one
  - {name: goal, plugin: goal, params: {cost_weight: 5.0}}

world:
  plugin: ground_world
  params: {source: map, file: maps/nav2_room.yaml, resolution: 0.05}

map:
  plugin: ground_truth

transport:
  plugin: ground_sim
  params: {vx_max: 0.8, vx_min: -0.35, wz_max: 1.9, ax_max: 2.5, ax_min: -2.5, az_max: 3.0,
           actuator_time_constant: 0.05, estimator: truth, radius: 0.2}

mission:
  start: [1.0, 2.0, 0]
  start_yaw: 0
  goals: [[7.0, 2.0, 0]]
  goal_tolerance: 0.25
  max_speed: 0.8
  timeout: 60

run:
  output: out/nav2_sim
  plots: false
