kind: rigid_arm
name: earth_arm
description: Earth prototype dynamically equivalent to the Moon arm (paper Table 3)
parameters:
  m1: 1.27 kg
  m2: 1.27 kg
  J1xx: 7.2e-05 kg*m^2
  J1yy: 0.20457818181818188 kg*m^2
  J1zz: 0.20457818181818188 kg*m^2
  J2xx: 7.200000000000002e-05 kg*m^2
  J2yy: 0.20457818181818188 kg*m^2
  J2zz: 0.20457818181818188 kg*m^2
  l1: 1.390220470405685 m
  l2: 1.390220470405685 m
  r1: 0.011121763763245479 m
  r2: 0.011121763763245479 m
  M1: 0.254 kg
  M2: 0.127 kg
  Ih1: 0.004909090909090911 kg*m^2
  Ih2: 0.004909090909090911 kg*m^2
  g: 9.81 m*s^-2
  Omega: 4.638266971290014 s^-1
controller:
  kind: sliding_mode
  gains:
    lambda: 8.163349869470425 s^-1
    K: 215.13520496959842 s^-2
    Delta: 0.13914800913870043 s^-1
options:
  J1: J1xx
