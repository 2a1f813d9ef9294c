# An arm of one's own, given as MJCF (models/arm6.xml: six hinge joints, joint damping,
# armature, position servos): the Earth arm (system 1) and its Moon version made by the MJCF
# similitude transform (system 2: gravity 1.62 m/s^2, twice the size, eight times the mass),
# both driven through their own position servos to the same joint angles. The servo gains are
# part of each model and scale with it, so the controller has no parameters to map.
name: arm6_servo
description: Six-joint MJCF arm, its own position servos, Earth and its scaled Moon version
system1: {model: ../models/arm6.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: position_servo
  designed_on: system1
reference:
  setpoint: {start: [0, 0, 0, 0, 0, 0], goal: [0.8, 0.5, -1.0, 0.6, -0.7, 1.0]}
duration: {system1: 3 s}
tolerance: 1e-9
expect_equivalent: true
