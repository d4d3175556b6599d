# Written by scripts/make_parking_map.py: a yard and a 1.6 m dead-end bay.
image: parking_bay.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
