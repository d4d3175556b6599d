# A walled 20 m x 12 m corridor maze (config/ground_omni_maze.yaml): four
# 0.3 m walls that leave a 3 m gap at alternate ends, so the way from the first
# corridor (x < 4) to the last (x > 16) winds through all five, plus pillars
# and a box that narrow the corridors to about 1.5 m.
bounds: {min: [0, 0], max: [20, 12], outside: wall}
boxes:
  - {center: [4, 4.5], size: [0.3, 9]}      # x = 4, from the bottom to y = 9
  - {center: [8, 7.5], size: [0.3, 9]}      # x = 8, from y = 3 to the top
  - {center: [12, 4.5], size: [0.3, 9]}     # x = 12, from the bottom to y = 9
  - {center: [16, 7.5], size: [0.3, 9]}     # x = 16, from y = 3 to the top
  - {center: [6, 1.5], size: [1.0, 1.0], yaw: 0.4}
  - {center: [14, 10.5], size: [1.2, 0.8]}
circles:
  - {center: [1.8, 6.0], radius: 0.5}
  - {center: [1.2, 9.0], radius: 0.4}
  - {center: [10.0, 6.0], radius: 0.6}
  - {center: [6.0, 10.4], radius: 0.5}
  - {center: [18.0, 5.0], radius: 0.5}
