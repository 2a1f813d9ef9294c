# Manufacturing tolerances under the paper's own controller: the Moon arm (system 1) and its
# Earth prototype (system 2) of Sec. VI.A, the sliding-mode law of Table 3 designed on the
# Earth arm (its model terms from the nominal Earth arm), mapped to the Moon by Eq. 31. The
# Earth arms are built within the machining tolerances of rigid_arm_pd_tolerances.yaml;
# `equiv-bench sweep` counts how many stay within 5e-3 rad of the Moon arm (docs/tolerances.md).
name: rigid_arm_sliding_mode_tolerances
description: Earth prototype built within machining tolerances, sliding-mode set-point move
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
tolerance: 5e-3
expect_equivalent: true
tolerances:
  budget: 5e-3   # rad: the joint-angle deviation a sampled arm may have (the yield counts these)
  system: system2
  samples: 1000
  seed: 1
  parameters:
    m1: {distribution: uniform, relative: 0.005}
    m2: {distribution: uniform, relative: 0.005}
    M1: {distribution: uniform, absolute: 2 g}
    M2: {distribution: uniform, absolute: 2 g}
    Ih1: {distribution: normal, relative: 0.02}
    Ih2: {distribution: normal, relative: 0.02}
    l1: {distribution: uniform, absolute: 0.5 mm}
    l2: {distribution: uniform, absolute: 0.5 mm}
