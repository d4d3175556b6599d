dynamics:
  params: {nx: 2}
costs:
  - plugin: quadratic_goal
