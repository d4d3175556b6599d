# A forest of the ground-MPPI literature: 0.2 trees/m^2 over a 50 m x 30 m
# field, trunks 0.25-0.5 m, at least 0.6 m apart, walled; keep-out discs
# around the start (0, 0) and the goal (45, 0). Format: docs/ground_world.md.
bounds: {min: [-5, -15], max: [50, 15], outside: wall}
forests:
  - area: {min: [0, -15], max: [50, 15]}
    density: 0.2
    radius: [0.25, 0.5]
    min_gap: 0.6
    seed: 1
    keep_out: [{center: [0, 0], radius: 2.5}, {center: [45, 0], radius: 2.5}]
