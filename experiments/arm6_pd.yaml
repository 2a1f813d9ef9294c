# The six-joint MJCF arm of arm6_servo.yaml under a PD law computed in Python (every physics
# step) and applied through torque motors that the runner adds on the six joints (the
# model's position servos on them are kept with zero force). The gains are designed on the
# Earth arm and mapped to the Moon arm by Eq. 32 (Kp by the torque scale, Kd by torque x time).
name: arm6_pd
description: Six-joint MJCF arm, a Python PD law through added torque motors, Earth and Moon
system1: {model: ../models/arm6.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: pd
  designed_on: system1
  joints: [shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3]
  actuators: motors
  gains:
    Kp: [400 N*m/rad, 400 N*m/rad, 150 N*m/rad, 30 N*m/rad, 30 N*m/rad, 30 N*m/rad]
    Kd: [40 N*m*s/rad, 40 N*m*s/rad, 15 N*m*s/rad, 3 N*m*s/rad, 3 N*m*s/rad, 3 N*m*s/rad]
reference:
  setpoint: {start: [0, 0, 0, 0, 0, 0], goal: [0.8, 0.5, -1.0, 0.6, -0.7, 1.0]}
duration: {system1: 3 s}
simulation: {loop: python}
tolerance: 1e-9
expect_equivalent: true
