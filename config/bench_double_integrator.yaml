# Optimizer benchmark: 3D double integrator, K = 2700, T = 150 (the paper's sizes).
# Run: build/bin/mppi_bench config/bench_double_integrator.yaml --json bench_di.json
controller: {rollouts: 2700, horizon: 150, dt: 0.02, rate: 50, lambda: 1.0, nu: 1.0, tail_init: zero, seed: 1, threads: 0}
dynamics: {plugin: double_integrator, params: {dims: 3, max_accel: 5.0}}
sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0, 1.0]}}
smoother: {plugin: savitzky_golay, params: {window: 51, order: 3, mode: mirror}}
costs:
  - {name: goal, plugin: quadratic_goal, params: {q: [4, 4, 4, 0.2, 0.2, 0.2], reference_dims: 3, terminal_weight: 10}}
mission: {start: [0, 0, 0], goals: [[5, 3, 1]], goal_tolerance: 0.3, max_speed: 2.0}
reference: {plugin: goal_sequence, params: {land: false, yaw_mode: fixed}}
