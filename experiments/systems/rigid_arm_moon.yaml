# Paper Table 1: the two-link elbow manipulator built for the Moon (system 1 of Sec. VI.A).
# Values as printed; J_xx = 0.044 is the table's value (m r^2 / 2 of the listed cylinder
# would be 0.048, see docs/paper_errata.md). The controller gains are the ones the paper
# *prints* for the Moon; `equiv-bench audit` shows they do not follow from the Earth gains.
kind: rigid_arm
name: moon_arm
description: Two-link elbow manipulator for the Moon (paper Table 1)
parameters:
  m1: 60 kg
  m2: 60 kg
  J1xx: 0.044 kg*m^2
  J1yy: 125.02 kg*m^2
  J1zz: 125.02 kg*m^2
  J2xx: 0.044 kg*m^2
  J2yy: 125.02 kg*m^2
  J2zz: 125.02 kg*m^2
  l1: 5.0 m
  l2: 5.0 m
  r1: 0.04 m
  r2: 0.04 m
  M1: 12 kg
  M2: 6 kg
  Ih1: 3.0 kg*m^2
  Ih2: 3.0 kg*m^2
  g: 1.64 m/s^2
  Omega: 1 1/s
controller:
  kind: sliding_mode
  gains:
    lambda: 1.76 1/s
    K: 10 1/s^2
    Delta: 0.03 1/s
