# The controller on a ROS 2 (DDS) network, stepping in lock-step with mppi_sim.
# Two processes (see docs/dds.md):
#   build/bin/mppi_sim config/dds_sim.yaml --domain 7 &
#   build/bin/mppi_run config/dds_controller.yaml --set transport.params.domain_id=7
# Same controller as config/forest_2d_foc.yaml (the paper's Table I); the world
# and the mission are given here too because the controller's map and its goal
# sequence are its own (the simulator has the same ones in dds_sim.yaml).
controller:
  backend: cpu
  rollouts: 2700
  horizon: 150
  dt: 0.02
  rate: 50
  lambda: 0.02
  nu: 1000
  noise_convention: paper
  weighting: total_cost
  tail_init: nominal
  seed: 1
  state_timeout: 0.5        # no fresh state for 0.5 s -> failsafe
  failsafe: hover           # hover | land | stop
  visualize_rollouts: 20    # sampled rollouts recorded for mppi/rollouts (0 = only the nominal line)

dynamics:
  plugin: quadrotor
  params: {mass: 0.716, inertia: [0.007, 0.007, 0.012], arm_length: 0.17, kF: 8.54858e-6, kM: 0.016,
           max_rotor_speed: 838}

sampler:
  plugin: gaussian
  params:
    sigma: [1.5811388300841898, 0.07071067811865475, 0.07071067811865475, 0.07071067811865475]

smoother:
  plugin: savitzky_golay
  params: {window: 51, order: 3, mode: mirror}

costs:
  - name: navigation
    plugin: quadrotor_navigation
    params: {w_collision: 1.0e8, w_limits: 1.0e5, ceiling: 8.5, unknown_policy: free}

world:
  plugin: forest
  params: {mode: 2d, size: [40, 40, 8.5], spacing: 4, radius: 0.16, resolution: [1, 1, 0.2]}

map:
  plugin: ground_truth

transport:
  plugin: dds
  params:
    domain_id: 0
    namespace: ""
    command_type: actuators     # actuator_msgs/Actuators on command/motor_speed
    lockstep: true              # step with mppi_sim (ClockMode simulated)
    loopback_only: true         # 127.0.0.1 only; set false (and interfaces/peers) for a real network
    odom_topic: odom
    odom_reliability: reliable
    odom_depth: 10
    frame_id: world
    child_frame_id: base_link
    rollouts_rate: 2
    diagnostics_rate: 1

mission:
  start: [0.0, 0.0, 1.0]
  start_yaw: 1.0267
  goals: [[23, 38, 1.5], [40, 23, 4], [22, 0, 8], [0, 22, 5]]
  goal_tolerance: 1.0
  max_speed: 1.5
  land: true
  timeout: 400

run:
  output: out/dds_controller
  plots: false
