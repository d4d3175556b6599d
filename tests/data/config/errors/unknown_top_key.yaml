dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
controler:
  rollouts: 10
