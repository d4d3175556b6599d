# Every shape of an obstacle file (docs/ground_world.md): a walled 20 m x 12 m
# yard with a post, two crates, an L-shaped wall and a few trees.
bounds: {min: [-10, -6], max: [10, 6], outside: wall}
circles:
  - {center: [-4, 2], radius: 0.3}
boxes:
  - {center: [2, -3], size: [1.2, 0.8], yaw: 0.4}
  - {center: [6, 3], size: [2, 1]}
polygons:
  - points: [[-2, -1], [1, -1], [1, -0.8], [-1.8, -0.8], [-1.8, 2], [-2, 2]]
forests:
  - {area: {min: [-9, -5], max: [-5, 5]}, density: 0.2, radius: [0.1, 0.2], min_gap: 0.5, seed: 4,
     keep_out: [{center: [-8, 0], radius: 1}]}
