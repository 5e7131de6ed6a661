image: map.pgm
mode: scale
resolution: 0.1
origin: [-1.5, 2.25, 0.0]
negate: 1
occupied_thresh: 0.65
free_thresh: 0.196
