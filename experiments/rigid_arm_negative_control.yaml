# Negative control: as rigid_arm_sliding_mode, but the Earth prototype is built with its
# elbow joint mass M2 10% heavy, so Pi_M2 differs. It must be reported NOT equivalent, with
# Pi_M2 named; the controller still uses the nominal (designed) Earth model.
name: rigid_arm_negative_control
description: Negative control, Earth arm with M2 10% off (breaks Pi_M2)
system1: systems/rigid_arm_moon.yaml
system2: {design: designs/rigid_arm_earth.yaml, errors: {M2: 0.10}}
controller:
  kind: sliding_mode
  designed_on: system2
  gains: {lambda: 10 1/s, K: 10 1/s^2, Delta: 0.17 1/s}
reference:
  setpoint: {start: [0, 0], goal: [pi/2, -pi/2]}
duration: {system2: 5 s}
simulation: {timestep: model}
tolerance: 1e-9
expect_equivalent: false
