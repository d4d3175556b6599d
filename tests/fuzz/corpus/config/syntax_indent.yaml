dynamics:
  plugin: double_integrator
   extra: 1
costs:
  - plugin: quadratic_goal
