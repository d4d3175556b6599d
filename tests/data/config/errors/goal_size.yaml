dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
mission:
  goals: [[1, 2, 3], [4]]
