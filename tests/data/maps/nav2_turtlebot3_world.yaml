image: 100by50_10.pgm
resolution: 0.050000
origin: [0.0, 0.0, 0.000000]
negate: 1
occupied_thresh: 0.65
free_thresh: 0.196
