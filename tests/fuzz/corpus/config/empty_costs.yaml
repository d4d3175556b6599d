dynamics:
  plugin: double_integrator
costs: []
