# The seven-joint arm of arm7_pd.yaml under the sliding-mode law (Eq. 28-31: its model terms from
# the nominal MJCF), Earth arm and its Moon version by the MJCF transform. The arm's joints have
# Coulomb friction (frictionloss) and limits: constraints that MuJoCo's solver resolves every step,
# and its stopping test is not scale-invariant. With the model's own tolerance (1e-8) the two arms
# stop at different iterates and differ by 1.2e-7 of the joint velocities' scale (the verdict's
# diagnosis names the solver settings); solver_tolerance: 0 runs every iteration on both, and they
# agree to rounding (docs/own_arm.md).
name: arm7_sliding_mode
description: Seven-joint MJCF arm under sliding mode, Earth and its scaled Moon version, the solver run to its last iteration
system1: {model: ../models/arm7.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: sliding_mode
  designed_on: system1
  gains: {lambda: 10 1/s, K: 20 1/s^2, Delta: 0.5 1/s}
reference:
  min_jerk:
    start: [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]
    goal: [0.5, -0.3, 0.3, -1.8, 0.4, 1.9, 0.3]
    duration: {system1: 1.5 s}
duration: {system1: 2.5 s}
simulation: {solver_tolerance: 0}
tolerance: 1e-9
expect_equivalent: true
