# The manipulator of the paper: 17 identical revolute modules of unit length (here 1 m), each
# with five joint angles 18 degrees apart, the base at the origin facing +x. Equal to the
# built-in arm paper-17: same states, densities, tolerance and sectors.
name: paper-17-file
unit: m
angle_unit: deg
base: {x: 0, y: 0, theta: 0}
modules:
  - kind: revolute
    length: 1
    angles: [-36, -18, 0, 18, 36]
    repeat: 17
# The defaults, written out: a tenth of a module per cell, 6-degree orientation bins, and a
# tolerance of two cells.
density:
  cell_size: 0.1
  orientation_bins: 60
tolerance: 0.2
