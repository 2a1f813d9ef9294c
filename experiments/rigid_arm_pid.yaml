# The rigid arm of Sec. VI.A under a PID controller designed on the Moon arm (system 1) and
# mapped to the Earth prototype by Eq. 27 (Kp by the torque scale, Kd by torque x time,
# Ki by torque / time), sampled with a zero-order hold every 0.01 units of tau (10 ms on the
# Moon, 2.16 ms on Earth): the sample period scales with 1/Omega too.
name: rigid_arm_pid
description: Rigid two-link arm, PID with zero-order hold, Moon and Earth
system1: systems/rigid_arm_moon.yaml
system2: {design: designs/rigid_arm_earth.yaml}
controller:
  kind: pid
  designed_on: system1
  gains: {Kp: 20000 N*m/rad, Ki: 8000 N*m/(rad*s), Kd: 12000 N*m*s/rad}
  period: {tau: 0.01}
reference:
  setpoint: {start: [0, 0], goal: [pi/2, -pi/2]}
duration: {tau: 25}
simulation: {timestep: model}
tolerance: 1e-9
expect_equivalent: true
