# Paper Table 3 exactly as printed (rounded): the Earth prototype and the sliding-mode gains
# the paper designed on it. Used by `equiv-bench audit` against Table 1; the designed Earth
# arm (unrounded) comes from ../designs/rigid_arm_earth.yaml.
kind: rigid_arm
name: earth_arm_published
description: Earth prototype as printed in paper Table 3
parameters:
  m1: 1.27 kg
  m2: 1.27 kg
  J1xx: 0.72 kg*cm^2
  J1yy: 0.20 kg*m^2
  J1zz: 0.20 kg*m^2
  J2xx: 0.72 kg*cm^2
  J2yy: 0.20 kg*m^2
  J2zz: 0.20 kg*m^2
  l1: 1.38 m
  l2: 1.38 m
  r1: 0.01 m
  r2: 0.01 m
  M1: 0.25 kg
  M2: 0.13 kg
  Ih1: 0.0049 kg*m^2
  Ih2: 0.0049 kg*m^2
  g: 9.81 m/s^2
  Omega: 4.66 1/s
controller:
  kind: sliding_mode
  gains:
    lambda: 10 1/s
    K: 10 1/s^2
    Delta: 0.17 1/s
