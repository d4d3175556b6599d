controller: {rollouts: 64, horizon: 20, lambda: 0.02, temperature: adaptive, ess_target: 0.01, lambda_min: 1e-3, lambda_max: 1e6}
dynamics: {plugin: double_integrator, params: {dims: 2}}
parameterization: {plugin: spline, params: {knots: 5, interpolation: cubic}}
costs:
  - {plugin: quadratic_goal}
