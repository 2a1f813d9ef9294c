# Paper Table 6 exactly as printed (rounded): the Moon link and its PD gains. Used by
# `equiv-bench audit` against Table 4; the designed Moon link comes from
# ../designs/flexible_link_moon.yaml.
kind: flexible_link
name: moon_link_published
description: Moon link as printed in paper Table 6
parameters:
  l: 5.7 m
  d: 0.057 m
  rho_v: 498.2 kg/m^3
  E: 12.1 GPa
  Ix: 88.1 cm^4
  Iy: 88.1 cm^4
  Ih1: 556.2 kg*m^2
  Ih2: 556.2 kg*m^2
  g: 1.635 m/s^2
  Omega: 0.171 1/s
controller:
  kind: pd
  gains:
    Kp: 162.57 N*m/rad
    Kd: 190.19 N*m*s/rad
