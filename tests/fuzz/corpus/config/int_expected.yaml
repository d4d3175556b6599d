dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
controller:
  rollouts: 2.5
