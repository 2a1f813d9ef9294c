# Paper Sec. VI.B: the flexible aluminium link on Earth (system 1, Table 4) and the Moon link
# designed from it (system 2, Table 6), both hub joints driven by the same PD law (Table 4
# gains, mapped to the Moon by Eq. 32) through a 1 rad step. Tip deflection, tip position and
# control effort are logged and plotted (Figs. 5-7): time x 5.85, length x 5.70, torque x 32.51.
name: flexible_link_pd
description: Paper Sec. VI.B, Figs. 5-7 (flexible link, PD, 1 rad step of both hub joints)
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
tolerance: 1e-7
expect_equivalent: true
paper_figures: {tip_deflection: "Fig. 5", tip_position: "Fig. 6", torques: "Fig. 7"}   # the plots that reproduce the paper's figures (named in their captions)
