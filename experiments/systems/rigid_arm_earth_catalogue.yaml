kind: rigid_arm
name: earth_arm_catalogue
description: Earth prototype of the Moon arm from catalogue motors and tubes, links
  at most 1.3 m
parameters:
  m1: 1.27 kg
  m2: 1.27 kg
  J1xx: 7.2e-05 kg*m^2
  J1yy: 0.20457818181818188 kg*m^2
  J1zz: 0.20457818181818188 kg*m^2
  J2xx: 7.200000000000002e-05 kg*m^2
  J2yy: 0.20457818181818188 kg*m^2
  J2zz: 0.20457818181818188 kg*m^2
  l1: 1.3 m
  l2: 1.3 m
  r1: 0.01 m
  r2: 0.01 m
  M1: 0.3 kg
  M2: 0.15 kg
  Ih1: 0.004909090909090911 kg*m^2
  Ih2: 0.004909090909090911 kg*m^2
  g: 9.81 m*s^-2
  Omega: 4.4810425804569 s^-1
controller:
  kind: sliding_mode
  gains:
    lambda: 7.886634941604144 s^-1
    K: 200.7974260786783 s^-2
    Delta: 0.134431277413707 s^-1
options:
  J1: J1xx
