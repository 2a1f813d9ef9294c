kind: flexible_link
name: moon_link
description: Flexible link for the Moon, dynamically equivalent to the Earth link
  (paper Table 6)
parameters:
  l: 5.702267293 m
  d: 0.05702267293 m
  rho_v: 498.2 kg*m^-3
  E: 1.21e+10 kg*m^-1*s^-2
  Ix: 8.810672078e-07 m^4
  Iy: 8.810672078e-07 m^4
  Ih1: 556.221559 kg*m^2
  Ih2: 556.221559 kg*m^2
  g: 1.635 m*s^-2
  Omega: 0.1709623935 s^-1
controller:
  kind: pd
  gains:
    Kp: 162.5732159 kg*m^2*s^-2
    Kd: 190.1859381 kg*m^2*s^-1
options:
  segments: 10
