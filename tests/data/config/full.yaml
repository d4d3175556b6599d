# A complete pipeline: every section given (test data for tests/config).
plugin_paths: [plugins]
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
  seed: 7
dynamics:
  plugin: quadrotor
  params:
    mass: 0.716
    inertia: [0.007, 0.007, 0.012]
sampler:
  plugin: gaussian
  params:
    sigma: [2.5, 5.0e-3, 5.0e-3, 5.0e-3]
smoother:
  plugin: savitzky_golay
  params: {window: 51, order: 3}
costs:
  - name: navigation
    plugin: quadrotor_navigation
    weight: 1.0
    params:
      w_goal: 2.5
      Q: [[2.5, 0], [0, 2.5]]
  - plugin: control_effort
    weight: 0.5
world:
  plugin: forest
  params: {size: [40, 40, 8.5]}
map:
  plugin: fov_observer
transport:
  plugin: simulator
mission:
  start: [0, 0, 0]
  start_yaw: 0.0
  goals: [[23, 38, 1.5], [40, 23, 4], [22, 0, 8], [0, 22, 5]]
  goal_tolerance: 1.0
  max_speed: 1.5
  timeout: 400

reference:
  plugin: goal_sequence
  params:
    land: true
    yaw_mode: next_goal
run:
  duration: 0
  output: "out/run 1"
  plots: false
  map_snapshot_period: 2.5
  log_level: warn
