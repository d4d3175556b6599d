# Written by scripts/make_dead_end_map.py: a yard with a pillar and a 1.4 m dead-end corridor.
image: dead_end.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
