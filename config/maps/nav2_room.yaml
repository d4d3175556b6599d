# A room of 8 m x 4 m at 0.05 m (map_server format): walls, one 0.8 m x 1.4 m block
# between (1, 2) and (7, 2). Used by config/nav2_sim.yaml and config/nav2_controller.yaml.
image: nav2_room.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
