# The prototype in the loop (docs/identify.md): the Moon arm of Sec. VI.A (system 1, the flight
# arm) and its Earth prototype's design (system 2). The prototype's PD controller samples at
# tau = 0.005 (1.08 ms on Earth, 5 ms on the Moon: the period scales too) and moves both joints
# along a minimum-jerk path in 2.5 Earth seconds, then holds. `equiv-bench predict` maps a
# log of the built prototype running this experiment to the Moon arm and bounds the error
# from what `equiv-bench identify` found; `run` shows the designed pair is equivalent.
# The tolerance suits a measured log (encoder noise is ~1e-4 of the angles' range).
name: rigid_arm_prototype_pd
description: Moon arm and its Earth prototype under PD at 1 kHz, minimum-jerk move (for predict)
system1: systems/rigid_arm_moon.yaml
system2: {design: designs/rigid_arm_earth.yaml}
controller:
  kind: pd
  designed_on: system2
  gains: {Kp: 400 N*m/rad, Kd: 60 N*m*s/rad}
  period: {tau: 0.005}
reference:
  min_jerk: {start: [0, 0], goal: [pi/2, -pi/2], duration: {system2: 2.5 s}}
duration: {system2: 5 s}
simulation: {timestep: model}
tolerance: {q: 1e-3, qd: 1e-2, torque: 1e-2}
expect_equivalent: true
