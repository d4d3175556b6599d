dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
  - plugin: quadratic_goal
