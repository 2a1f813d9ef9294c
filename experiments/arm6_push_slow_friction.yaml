# Negative control of arm6_push_slow.yaml: the Moon box's sliding friction 20% higher.
name: arm6_push_slow_friction
description: "Negative control of arm6_push_slow: the Moon box 20% more friction; the box named"
system1: {model: ../models/arm6_box.xml}
system2:
  scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}
  errors: {"geom.box_geom.friction[0]": 0.20}   # the Moon box's sliding friction 20% higher
controller:
  kind: position_servo
  designed_on: system1
reference:
  min_jerk:
    start: [-1.1, -0.259, 1.174, -0.915, 0, pi/2]
    goal: [0.9, -0.259, 1.174, -0.915, 0, pi/2]
    duration: {system1: 1 s}
duration: {system1: 2.5 s}
simulation: {solver_tolerance: 0}
tolerance: 1e-9
expect_equivalent: false
