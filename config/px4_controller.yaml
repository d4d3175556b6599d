# The controller of config/forest_3d_poc.yaml on a PX4 vehicle in Offboard mode, over PX4's
# uXRCE-DDS topics (docs/px4.md). Against the simulated PX4 vehicle, two processes in lock-step:
#   build/bin/mppi_sim config/forest_3d_poc.yaml --px4 --domain 8 --output out/px4_sim &
#   build/bin/mppi_run config/px4_controller.yaml --set transport.params.domain_id=8
# On a real PX4 (SITL or hardware, through the Micro XRCE-DDS Agent): lockstep: false,
# loopback_only: false, and decide whether this program may arm and switch (arm, set_offboard);
# the world and map below are then the controller's assumed obstacles, not the real ones.
# Everything but the transport is forest_3d_poc.yaml's.
controller:
  backend: cpu            # cpu | cuda | auto
  rollouts: 2700          # K
  horizon: 150            # T (t_p = 3 s), the paper's (T 100 flies too: docs/results.md)
  dt: 0.02                # [s]
  rate: 50                # [Hz]
  lambda: 300            # DEVIATION: paper 0.02 (ESS = 1 with its costs); ESS ~ 30 here
  nu: 1000
  noise_convention: paper # du ~ N(0, Sigma)
  weighting: total_cost
  tail_init: nominal      # hover thrust
  threads: 0              # all cores
  control_cost_scale: 0   # DEVIATION: paper 1; its control terms alone decide the weights (docs/results.md)
  seed: 1

dynamics:
  plugin: quadrotor
  params: {mass: 0.716, inertia: [0.007, 0.007, 0.012], arm_length: 0.17, kF: 8.54858e-6, kM: 0.016,
           max_rotor_speed: 838,
           # ADDITION (paper: none): external-force observer (wind, mass error) in the prediction
           # model; it lets the paper's v_max and goal tolerance work (docs/results.md).
           disturbance_observer: true, disturbance_time_constant: 1.0}

sampler:
  plugin: gaussian
  params:
    # DEVIATION: the paper's Sigma_u = diag(2.5, 5e-3, 5e-3, 5e-3) (std devs 1.58, 0.0707 x 3)
    # random-walks the attitude over the horizon; std devs [N, N m, N m, N m]:
    sigma: [0.5, 0.01, 0.01, 0.005]

smoother:
  plugin: savitzky_golay
  params: {window: 51, order: 3, mode: mirror}

costs:
  - name: navigation
    plugin: quadrotor_navigation
    params:
      w_collision: 1.0e8
      w_limits: 1.0e5
      ceiling: 8.5
      unknown_policy: free
      # DEVIATIONS (docs/results.md): stiffer goal term with a linear tail beyond 0.5 m, velocity
      # weights (cruise speed), a 0.15 m lookup margin and a 0.4 m ground clearance (off while landing).
      q_slow: [100, 100, 25, 1, 1, 50, 20, 20, 100, 0, 0, 0]
      q_fast: [100, 100, 25, 1, 1, 50, 20, 20, 100, 0, 0, 0]
      goal_linear_beyond: 0.5
      collision_radius: 0.15
      ground_clearance: 0.4

world:
  plugin: forest
  params: {mode: 3d, size: [40, 40, 8.5], spacing: 4, radius: 0.16, resolution: [1, 1, 0.2]}

map:
  plugin: fov_observer
  params: {fov: [5, 5, 3], units: m, anchor: forward, orientation: goal_angle}

transport:
  plugin: px4
  params:
    domain_id: 0                # PX4's UXRCE_DDS_DOM_ID
    px4_namespace: ""           # PX4's client namespace: topics rt/<ns>/fmu/...
    setpoint: thrust_torque     # thrust_torque | body_rates | actuator_motors
    fallback: hover             # hover | land | stop_heartbeat
    heartbeat_rate: 10          # [Hz] OffboardControlMode
    arm: true                   # send the arm command (off: the pilot arms)
    set_offboard: true          # send the switch to Offboard (off: the pilot switches)
    max_thrust: 0               # [N] 0: the dynamics' (24.0 N for the hummingbird)
    lockstep: true              # with mppi_sim --px4 (simulated time)
    loopback_only: true

mission:
  start: [0.0, 0.0, 1.0]
  start_yaw: 1.0267        # towards G1
  goals: [[23, 38, 1.5], [40, 23, 4], [22, 0, 8], [0, 22, 5]]
  goal_tolerance: 1.0      # [m] the paper's
  max_speed: 1.5          # [m/s] the paper's v_max (C2)
  timeout: 400

reference:
  plugin: goal_sequence
  params:
    land: true
    landed_tolerance: 0.4     # DEVIATION: default 0.15; the C1 ground test keeps predicted centres above 0

run:
  output: out/px4_controller
  plots: true
