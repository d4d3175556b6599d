# The MPPI comparison task's costmap (scripts/make_comparison_costmap.py).
# mode raw: each pixel value is the cell's costmap value (read with map_values: cost).
image: comparison_costmap.pgm
resolution: 0.1
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: raw
