# A mixed arm: revolute joints of 25 cm links alternating with prismatic stages that slide
# 10 to 25 cm along their x axis. The modules differ, so the densities are built by the
# general sequential convolution (the paper's eq. 6). Length scale: the mean reach, 0.25 m.
name: mixed-8
unit: m
angle_unit: deg
base: {x: 0, y: 0, theta: 0}
modules:
  - {kind: revolute, name: joint-1, length: 0.25, angles: [-36, -18, 0, 18, 36]}
  - {kind: prismatic, name: slide-1, axis: 0, extensions: [0.1, 0.175, 0.25]}
  - {kind: revolute, name: joint-2, length: 0.25, angles: [-36, -18, 0, 18, 36]}
  - {kind: prismatic, name: slide-2, axis: 0, extensions: [0.1, 0.175, 0.25]}
  - {kind: revolute, name: joint-3, length: 0.25, angles: [-36, -18, 0, 18, 36]}
  - {kind: prismatic, name: slide-3, axis: 0, extensions: [0.1, 0.175, 0.25]}
  - {kind: revolute, name: joint-4, length: 0.25, angles: [-36, -18, 0, 18, 36]}
  - {kind: prismatic, name: slide-4, axis: 0, extensions: [0.1, 0.175, 0.25]}
