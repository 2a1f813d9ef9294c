# Manufacturing tolerances on the Earth prototype of Sec. VI.A: the Moon arm
# (system 1) and its Earth prototype (system 2), a PD law designed on the Earth arm and mapped
# to the Moon by Eq. 32, a set-point move from (0, 0) to (pi/2, -pi/2). The nominal pair is
# equivalent to rounding; `equiv-bench sensitivity` ranks the pi groups of the Earth arm and
# `equiv-bench sweep` builds 200 Earth arms within the machining tolerances below and counts
# how many stay within 1e-3 rad of the Moon arm (docs/tolerances.md).
# J1yy and J2yy are not toleranced: for these thin links J_yy = J_zz to within J_xx (a real
# body's inertias), so J_yy cannot vary on its own by more than J_xx / J_yy = 0.035%.
name: rigid_arm_pd_tolerances
description: Earth prototype built within machining tolerances, PD set-point move
system1: systems/rigid_arm_moon.yaml
system2: {design: designs/rigid_arm_earth.yaml}
controller:
  kind: pd
  designed_on: system2
  gains: {Kp: 400 N*m/rad, Kd: 60 N*m*s/rad}
reference:
  setpoint: {start: [0, 0], goal: [pi/2, -pi/2]}
duration: {system2: 5 s}
simulation: {timestep: model}
tolerance: 1e-3
expect_equivalent: true
tolerances:
  budget: 1e-3   # rad: the joint-angle deviation a sampled arm may have (the yield counts these)
  system: system2
  samples: 200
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
