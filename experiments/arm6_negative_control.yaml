# Negative control for the MJCF arm: as arm6_servo.yaml, but the Moon arm's forearm is built
# 5% heavy. It must be reported NOT equivalent, with the forearm's mass named among the model
# fields that break the common scale.
name: arm6_negative_control
description: Six-joint MJCF arm, Moon version with the forearm 5% heavy (breaks the common scale)
system1: {model: ../models/arm6.xml}
system2:
  scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}
  errors: {body.forearm.mass: 0.05}
controller:
  kind: position_servo
  designed_on: system1
reference:
  setpoint: {start: [0, 0, 0, 0, 0, 0], goal: [0.8, 0.5, -1.0, 0.6, -0.7, 1.0]}
duration: {system1: 3 s}
tolerance: 1e-9
expect_equivalent: false
