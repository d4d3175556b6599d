# mppi_sim's side of the two-process run (see docs/dds.md and config/dds_controller.yaml):
#   build/bin/mppi_sim config/dds_sim.yaml --domain 7
# The plant, wind, sensors, estimator, world and mission come from here; the
# controller sections are read for the rate only (mppi_sim builds no optimizer).
# Over DDS the controller's computation time is not on the wire: the command is
# applied `delay` after the state it was computed from (delay_mode: fixed).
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
  plugin: simulator
  params: {wind: true, noise: true, model_error: 0.10, delay_mode: fixed, delay: 0.0}

mission:
  start: [0.0, 0.0, 1.0]
  start_yaw: 1.0267
  goals: [[23, 38, 1.5], [40, 23, 4], [22, 0, 8], [0, 22, 5]]
  goal_tolerance: 1.0
  max_speed: 1.5
  land: true
  timeout: 400

run:
  output: out/dds_sim
  plots: true
