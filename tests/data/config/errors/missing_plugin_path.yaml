dynamics:
  plugin: double_integrator
costs:
  - plugin: quadratic_goal
plugin_paths: [does_not_exist]
