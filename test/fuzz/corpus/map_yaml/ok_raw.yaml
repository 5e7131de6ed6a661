image: "map.pgm"
mode: raw
resolution: 0.05
origin: [0, 0, 0]
negate: false
occupied_thresh: 0.9
free_thresh: 0.1
