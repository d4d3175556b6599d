dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
mission:
  start: [1, 2, 3]
