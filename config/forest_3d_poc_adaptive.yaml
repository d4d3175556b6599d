# The paper's main scenario (config/forest_3d_poc.yaml) with the paper's Table I temperature
# and control terms (lambda 0.02, control_cost_scale 1) and the adaptive temperature: every
# update chooses the temperature of the weights so that the effective sample size is 0.2 % of K
# (5.4 of 2700), instead of the hand-tuned lambda 300 with the control terms off. R = lambda
# Sigma^-1 keeps the paper's lambda. Other scenarios: the same four settings as --set overrides
# (docs/results.md, "Adaptive temperature").  Run:  build/bin/mppi_run config/forest_3d_poc_adaptive.yaml
controller:
  backend: cpu            # cpu | cuda | auto
  rollouts: 2700          # K
  horizon: 150            # T (t_p = 3 s), the paper's (T 100 flies too: docs/results.md)
  dt: 0.02                # [s]
  rate: 50                # [Hz]
  lambda: 0.02            # the paper's (in R = lambda Sigma^-1; alone it collapses the weights, ESS = 1)
  temperature: adaptive   # the weights' temperature chosen every update for ESS = ess_target x K
  ess_target: 0.002       # 5.4 of 2700 rollouts (docs/results.md, "Adaptive temperature")
  nu: 1000
  noise_convention: paper # du ~ N(0, Sigma)
  weighting: total_cost
  tail_init: nominal      # hover thrust
  threads: 0              # all cores
  control_cost_scale: 1   # the paper's control terms
  seed: 1

dynamics:
  plugin: quadrotor
  params: {mass: 0.716, inertia: [0.007, 0.007, 0.012], arm_length: 0.17, kF: 8.54858e-6, kM: 0.016,
           max_rotor_speed: 838,
           # ADDITION (paper: none): external-force observer (wind, mass error) in the prediction
           # model; it lets the paper's v_max and goal tolerance work (docs/results.md).
           disturbance_observer: true, disturbance_time_constant: 1.0}

sampler:
  plugin: gaussian
  params:
    # DEVIATION: the paper's Sigma_u = diag(2.5, 5e-3, 5e-3, 5e-3) (std devs 1.58, 0.0707 x 3)
    # random-walks the attitude over the horizon; std devs [N, N m, N m, N m]:
    sigma: [0.5, 0.01, 0.01, 0.005]

smoother:
  plugin: savitzky_golay
  params: {window: 51, order: 3, mode: mirror}

costs:
  - name: navigation
    plugin: quadrotor_navigation
    params:
      w_collision: 1.0e8
      w_limits: 1.0e5
      ceiling: 8.5
      unknown_policy: free
      # DEVIATIONS (docs/results.md): stiffer goal term with a linear tail beyond 0.5 m, velocity
      # weights (cruise speed), a 0.15 m lookup margin and a 0.4 m ground clearance (off while landing).
      q_slow: [100, 100, 25, 1, 1, 50, 20, 20, 100, 0, 0, 0]
      q_fast: [100, 100, 25, 1, 1, 50, 20, 20, 100, 0, 0, 0]
      goal_linear_beyond: 0.5
      collision_radius: 0.15
      ground_clearance: 0.4

world:
  plugin: forest
  params: {mode: 3d, size: [40, 40, 8.5], spacing: 4, radius: 0.16, resolution: [1, 1, 0.2]}

map:
  plugin: fov_observer
  params: {fov: [5, 5, 3], units: m, anchor: forward, orientation: goal_angle}

transport:
  plugin: simulator
  params: {wind: true, noise: true, model_error: 0.10, delay_mode: fixed, delay: 0.02}

mission:
  start: [0.0, 0.0, 1.0]
  start_yaw: 1.0267        # towards G1
  goals: [[23, 38, 1.5], [40, 23, 4], [22, 0, 8], [0, 22, 5]]
  goal_tolerance: 1.0      # [m] the paper's
  max_speed: 1.5          # [m/s] the paper's v_max (C2)
  timeout: 400

reference:
  plugin: goal_sequence
  params:
    land: true
    landed_tolerance: 0.4     # DEVIATION: default 0.15; the C1 ground test keeps predicted centres above 0

run:
  output: out/forest_3d_poc_adaptive
  plots: true
