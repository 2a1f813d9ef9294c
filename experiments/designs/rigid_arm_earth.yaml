# Sec. VI.A: design the Earth prototype equivalent to the Moon arm. The paper fixes gravity
# (it cannot be altered), the mass and the long-axis inertia of link 1; every other
# parameter of the Earth arm follows from the pi groups of Table 2.
system: ../systems/rigid_arm_moon.yaml
name: earth_arm
description: Earth prototype dynamically equivalent to the Moon arm (paper Table 3)
fix:
  g: 9.81 m/s^2
  m1: 1.27 kg
  J1xx: 0.72 kg*cm^2
output: ../systems/rigid_arm_earth.yaml
