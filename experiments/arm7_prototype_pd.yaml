# The prototype in the loop for an MJCF arm of one's own (docs/identify.md): the Moon arm
# (system 1, the flight arm: models/arm7_moon.xml, written by `equiv-bench scale` from
# models/arm7.xml with gravity 1.62 m/s^2, twice the size and eight times the mass) and its Earth
# prototype's design (system 2: models/arm7.xml). A PD law designed on the prototype, sampling
# every millisecond on Earth (3.5 ms on the Moon: the period scales too), moves every joint
# along a minimum-jerk path in 1.5 Earth seconds, then holds. `equiv-bench predict` maps a log
# of the built prototype running this experiment to the Moon arm, with the bound from
# `equiv-bench identify models/arm7.xml LOG`.
name: arm7_prototype_pd
description: Moon arm and its Earth prototype (seven-joint MJCF) under PD at 1 kHz, minimum-jerk move (for predict)
system1: {model: ../models/arm7_moon.xml}
system2: {model: ../models/arm7.xml}
controller:
  kind: pd
  designed_on: system2
  gains:
    Kp: [300 N*m/rad, 300 N*m/rad, 250 N*m/rad, 250 N*m/rad, 40 N*m/rad, 40 N*m/rad, 20 N*m/rad]
    Kd: [30 N*m*s/rad, 30 N*m*s/rad, 25 N*m*s/rad, 25 N*m*s/rad, 3 N*m*s/rad, 3 N*m*s/rad, 1.5 N*m*s/rad]
  period: {system2: 1 ms}
reference:
  min_jerk:
    start: [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]
    goal: [0.5, -0.3, 0.3, -1.8, 0.4, 1.9, 0.3]
    duration: {system2: 1.5 s}
duration: {system2: 2.5 s}
tolerance: {q: 1e-3, qd: 1e-2, torque: 1e-2}
expect_equivalent: true
