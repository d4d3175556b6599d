manifest_version: 1
program: mppi_sim
command_line: [mppi_sim, config/double_integrator.yaml, --seed, 5]
working_directory: /src
config_file: /src/config/double_integrator.yaml
seed: 5
faults: ""
core: {version: 0.1.0, abi: 5, git_revision: unknown, git_dirty: false}
machine: {cpu: x, cores: 2}
plugins:
  - {instance: dynamics, role: dynamics, plugin: double_integrator, library: /lib/x.so, version: 1.0.0, sha256: 00}
config: |
  controller: {rollouts: 512, horizon: 40, dt: 0.05, rate: 20, lambda: 1.0, nu: 1000, tail_init: zero, seed: 1}
  dynamics: {plugin: double_integrator, params: {dims: 3, max_accel: 5.0}}
  sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0, 1.0]}}
  smoother: {plugin: savitzky_golay, params: {window: 9, order: 2, mode: history}}
  costs:
    - {name: goal, plugin: quadratic_goal, params: {q: [4, 4, 4, 0.2, 0.2, 0.2], reference_dims: 3}}
  transport: {plugin: model_sim}
  mission: {start: [0, 0, 0], goals: [[5, 3, 1], [0, 6, 2]], goal_tolerance: 0.3, max_speed: 2.0, timeout: 60}
  reference: {plugin: goal_sequence, params: {land: false, yaw_mode: fixed}}
  run: {output: out/double_integrator, plots: false}
