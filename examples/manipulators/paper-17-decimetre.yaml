# The paper's arm at a tenth of the size: 17 revolute modules of 10 cm. Every default (cell
# size, tolerance, sectors) scales with the modules, so the arm answers the paper arm's
# queries scaled by 0.1 with the same states.
name: paper-17-decimetre
unit: cm
angle_unit: deg
base: [0, 0, 0]
modules:
  - kind: revolute
    length: 10
    count: 5
    step: 18
    repeat: 17
