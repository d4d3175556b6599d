dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
    weigth: 2
