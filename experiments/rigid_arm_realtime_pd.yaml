# A distorted prototype in the loop (docs/distortion.md): the Moon arm of Sec. VI.A (system 1,
# the flight arm) and its Earth prototype built from catalogue parts
# (designs/rigid_arm_earth_catalogue.yaml, searched for this experiment and written to
# systems/rigid_arm_earth_catalogue.yaml). The controller is the flight arm's (PD, mapped to the
# prototype by Eq. 27), sampled at tau = 0.005; both joints follow a minimum-jerk path over
# tau = 11.6 (2.5 s on the exact Earth prototype; Kp, Kd are 400 and 60 there), then hold. Not equivalent: the prototype's
# shorter links and off-size motor distort Pi_l1, Pi_l2 and Pi_M2; `predict` corrects for it.
name: rigid_arm_realtime_pd
description: Moon arm and its real-time (time scale 1) Earth prototype under PD, minimum-jerk move (distorted)
system1: systems/rigid_arm_moon.yaml
system2: systems/rigid_arm_earth_realtime.yaml
controller:
  kind: pd
  designed_on: system1
  gains: {Kp: 11362 N*m/rad, Kd: 7905 N*m*s/rad}
  period: {tau: 0.005}
reference:
  min_jerk: {start: [0, 0], goal: [pi/2, -pi/2], duration: {tau: 11.6}}
duration: {tau: 23.2}
simulation: {timestep: model}
tolerance: {q: 1e-3, qd: 1e-2, torque: 1e-2}
expect_equivalent: false
