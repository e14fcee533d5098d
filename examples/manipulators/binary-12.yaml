# A binary manipulator: 12 modules of two states each (a binary actuator either straight or
# bent to the left), 4096 configurations in all.
name: binary-12
unit: m
angle_unit: deg
modules:
  - kind: binary
    states:
      - {x: 0.2, y: 0, theta: 0}
      - {x: 0.19, y: 0.05, theta: 24}
    repeat: 12
