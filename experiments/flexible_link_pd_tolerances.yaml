# Manufacturing tolerances on the Moon link of Sec. VI.B: the flexible aluminium link on Earth
# (system 1) and the Moon link designed from it (system 2), both hub joints driven by the PD
# law of Table 4 (mapped to the Moon by Eq. 32) through a 1 rad step. `equiv-bench sweep`
# builds Moon links within the tolerances below (length, section, material, hub inertias) and
# counts how many stay within 2e-2 rad of the Earth link's nondimensional joint angles
# (docs/tolerances.md). Each run is 31,950 steps of the 5-segment modal link (153,733 of the
# uniform 10-segment chain it had before: docs/tolerances.md measures both side by side).
name: flexible_link_pd_tolerances
description: Moon link built within machining and material tolerances, PD step of both hub joints
system1: systems/flexible_link_earth.yaml
system2: {design: designs/flexible_link_moon.yaml}
controller:
  kind: pd
  designed_on: system1
  gains: {Kp: 5.0 N*m/rad, Kd: 1.0 N*m*s/rad}
reference:
  setpoint: {start: [0, 0], goal: [1, 1]}
duration: {system1: 6 s}
simulation: {timestep: model}
tolerance: 2e-2
expect_equivalent: true
tolerances:
  budget: 2e-2   # rad: the joint-angle deviation a sampled arm may have (the yield counts these)
  system: system2
  samples: 200
  seed: 1
  parameters:
    l: {distribution: uniform, absolute: 5 mm}
    Ix: {distribution: uniform, relative: 0.02}
    Iy: {distribution: uniform, relative: 0.02}
    E: {distribution: normal, relative: 0.02}
    rho_v: {distribution: normal, relative: 0.01}
    Ih1: {distribution: normal, relative: 0.02}
    Ih2: {distribution: normal, relative: 0.02}
