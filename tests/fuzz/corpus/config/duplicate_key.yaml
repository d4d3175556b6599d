dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
controller:
  rollouts: 10
  horizon: 20
  rollouts: 30
