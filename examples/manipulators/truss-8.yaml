# Eight variable-geometry-truss-like modules given as custom modules of three states: straight,
# bent left and bent right by 18 degrees along an arc of 20 cm. Each body is the outline of the
# truss: base plate (10 cm wide), left rail, distal plate, right rail.
name: truss-8
unit: m
angle_unit: deg
modules:
  - kind: custom
    name: truss
    repeat: 8
    states:
      - x: 0.2
        y: 0
        theta: 0
        body: [[0, -0.05], [0, 0.05], [0.2, 0.05], [0.2, -0.05], [0, -0.05]]
      - x: 0.1967
        y: 0.0312
        theta: 18
        body: [[0, -0.05], [0, 0.05], [0.1813, 0.0788], [0.2122, -0.0164], [0, -0.05]]
      - x: 0.1967
        y: -0.0312
        theta: -18
        body: [[0, -0.05], [0, 0.05], [0.2122, 0.0164], [0.1813, -0.0788], [0, -0.05]]
