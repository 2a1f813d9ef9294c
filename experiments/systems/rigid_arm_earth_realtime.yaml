kind: rigid_arm
name: earth_arm_realtime
description: Real-time Earth prototype of the Moon arm (time scale 1), catalogue motors,
  links at most 1.3 m
parameters:
  m1: 1.27 kg
  m2: 1.27 kg
  J1xx: 0.0011586310448259028 kg*m^2
  J1yy: 3.2920921187303267 kg*m^2
  J1zz: 3.2920921187303267 kg*m^2
  J2xx: 0.0011586310448259028 kg*m^2
  J2yy: 3.2920921187303267 kg*m^2
  J2zz: 3.2920921187303267 kg*m^2
  l1: 1.3 m
  l2: 1.3 m
  r1: 0.044614907642545616 m
  r2: 0.044614907642545616 m
  M1: 0.3 kg
  M2: 0.15 kg
  Ih1: 0.07899757123812974 kg*m^2
  Ih2: 0.07899757123812974 kg*m^2
  g: 9.81 m*s^-2
  Omega: 1.0 s^-1
controller:
  kind: sliding_mode
  gains:
    lambda: 1.76 s^-1
    K: 10.0 s^-2
    Delta: 0.03 s^-1
options:
  J1: J1xx
