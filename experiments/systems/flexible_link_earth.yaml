# Paper Table 4: a single flexible aluminium link on a two-joint hub, built on Earth
# (system 1 of Sec. VI.B). Ix = Iy = d^4 / 12 for the 1 cm square section (the table prints
# 0.083 cm^4, rounded; the paper's 55.59 rad/s needs the exact value). Base: rho_v, l, Omega.
# The link is modelled by 5 hinged segments whose joint stiffnesses are fitted to the first three
# hub-beam modes of each plane (docs/flexible_link.md); `discretisation: uniform` with
# `segments: 10` is the uniform chain used before (first mode +0.22%).
kind: flexible_link
name: earth_link
description: Single flexible link on a two-actuator hub, Earth (paper Table 4)
parameters:
  l: 1.0 m
  d: 0.01 m
  rho_v: 2700 kg/m^3
  E: 69 GPa
  Ix: (1 cm)**4 / 12
  Iy: (1 cm)**4 / 12
  Ih1: 0.5 kg*m^2
  Ih2: 0.5 kg*m^2
  g: 9.81 m/s^2
  Omega: 1 1/s
controller:
  kind: pd
  gains:
    Kp: 5.0 N*m/rad
    Kd: 1.0 N*m*s/rad
options:
  discretisation: modal
  segments: 5
