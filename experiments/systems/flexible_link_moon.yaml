kind: flexible_link
name: moon_link
description: Flexible link for the Moon, dynamically equivalent to the Earth link
  (paper Table 6)
parameters:
  l: 5.702267292688441 m
  d: 0.057022672926884406 m
  rho_v: 498.2 kg*m^-3
  E: 12100000000.0 kg*m^-1*s^-2
  Ix: 8.810672077640649e-07 m^4
  Iy: 8.810672077640649e-07 m^4
  Ih1: 556.2215589884426 kg*m^2
  Ih2: 556.2215589884426 kg*m^2
  g: 1.635 m*s^-2
  Omega: 0.17096239348381811 s^-1
controller:
  kind: pd
  gains:
    Kp: 162.57321589187308 kg*m^2*s^-2
    Kd: 190.18593806392974 kg*m^2*s^-1
options:
  discretisation: modal
  segments: 5
