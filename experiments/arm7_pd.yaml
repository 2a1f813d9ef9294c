# A seven-joint collaborative arm of one's own (models/arm7.xml: the Franka Emika Panda's
# published kinematics and link inertials, joint armature, damping and friction, one torque
# motor per joint): the Earth arm (system 1) and its Moon version by the MJCF similitude
# transform (system 2: gravity 1.62 m/s^2, twice the size, eight times the mass). A PD law
# designed on the Earth arm, mapped to the Moon arm by Eq. 32, drives both through their own
# motors along a minimum-jerk move from the ready pose.
name: arm7_pd
description: Seven-joint MJCF arm, PD through its own torque motors, Earth and its scaled Moon version
system1: {model: ../models/arm7.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: pd
  designed_on: system1
  gains:
    Kp: [300 N*m/rad, 300 N*m/rad, 250 N*m/rad, 250 N*m/rad, 40 N*m/rad, 40 N*m/rad, 20 N*m/rad]
    Kd: [30 N*m*s/rad, 30 N*m*s/rad, 25 N*m*s/rad, 25 N*m*s/rad, 3 N*m*s/rad, 3 N*m*s/rad, 1.5 N*m*s/rad]
reference:
  min_jerk:
    start: [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]
    goal: [0.5, -0.3, 0.3, -1.8, 0.4, 1.9, 0.3]
    duration: {system1: 1.5 s}
duration: {system1: 2.5 s}
tolerance: 1e-9
expect_equivalent: true
