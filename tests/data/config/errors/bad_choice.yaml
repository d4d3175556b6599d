dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
controller:
  backend: gpu
