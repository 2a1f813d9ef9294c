# Paper Sec. VI.C, Fig. 8: without compensation the as-built Moon arm is not equivalent.
# System 2 is the Earth arm with c_v = 50 on both joints; system 1 the Moon arm that should
# have c_v = 6630 but is built with the listed errors (m2 +50%, J1yy and J2yy +100%, M1 +50%,
# I2h +75%, c_v left at 50). J1zz and J2zz are doubled with J_yy so that the inertias stay
# those of a real body (J_xx + J_zz >= J_yy); they do not enter the planar dynamics.
# A PID designed on the Earth arm is mapped to the Moon by Eq. 27.
name: rigid_arm_friction_uncompensated
description: Paper Sec. VI.C, as-built Moon arm with pi-group errors, compensation false
system1:
  design: designs/rigid_arm_moon_friction.yaml
  errors: {m2: 0.5, J1yy: 1.0, J1zz: 1.0, J2yy: 1.0, J2zz: 1.0, M1: 0.5, Ih2: 0.75}
  set: {cv1: 50 kg*m^2/s, cv2: 50 kg*m^2/s}
system2: {design: designs/rigid_arm_moon_friction.yaml, side: system1}
controller:
  kind: pid
  designed_on: system2
  gains: {Kp: 300 N*m/rad, Ki: 300 N*m/(rad*s), Kd: 30 N*m*s/rad}
  compensation: false
reference:
  setpoint: {start: [0, 0], goal: [pi/2, -pi/2]}
duration: {system2: 5 s}
tolerance: 1e-6
expect_equivalent: false
paper_figures: {angles: "Fig. 8"}   # the plots that reproduce the paper's figures (named in their captions)
