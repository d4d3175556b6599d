costs:
  - plugin: quadratic_goal
controller:
  rollouts: 10
