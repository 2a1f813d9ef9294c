# Paper Sec. VI.A: the Moon arm (system 1) and its Earth prototype (system 2, designed from
# it), a sliding-mode controller designed on the Earth prototype (Table 3 gains) and mapped to
# the Moon arm by Eq. 31; a set-point move from (0, 0) to (pi/2, -pi/2) in 5 Earth seconds
# (23.2 Moon seconds). The steps scale with 1/Omega, so the two runs must agree to rounding.
name: rigid_arm_sliding_mode
description: Paper Sec. VI.A, Figs. 3-4 (rigid two-link arm, sliding mode, Moon and Earth)
system1: systems/rigid_arm_moon.yaml
system2: {design: designs/rigid_arm_earth.yaml}
controller:
  kind: sliding_mode
  designed_on: system2
  gains: {lambda: 10 1/s, K: 10 1/s^2, Delta: 0.17 1/s}
reference:
  setpoint: {start: [0, 0], goal: [pi/2, -pi/2]}
duration: {system2: 5 s}
simulation: {timestep: model}
tolerance: 1e-9
expect_equivalent: true
paper_figures: {angles: "Fig. 3", torques_dimensional: "Fig. 4"}   # the plots that reproduce the paper's figures (named in their captions)
