# The paper's Earth prototype of the Moon arm (Sec. VI.A) from parts one can buy: the exact
# design (rigid_arm_earth.yaml) asks for a 0.254 kg and a 0.127 kg motor, 11.12 mm link radii
# and 1.3902 m links. Here the motors come from a range of three sizes, the link radii from
# standard tube sizes (outer diameter 12 to 30 mm), the links within what the test cell holds.
# `equiv-bench design rigid_arm_earth_catalogue.yaml --experiment ../rigid_arm_distorted_pd.yaml`
# finds the parts of least predicted deviation of that experiment's motion and torques.
system: ../systems/rigid_arm_moon.yaml
name: earth_arm_catalogue
description: Earth prototype of the Moon arm from catalogue motors and tubes, links at most 1.3 m
fix:
  g: 9.81 m/s^2
  m1: 1.27 kg
  J1xx: 0.72 kg*cm^2
choose:
  M1: [0.1 kg, 0.15 kg, 0.3 kg]
  M2: [0.1 kg, 0.15 kg, 0.3 kg]
  r1: [6 mm, 8 mm, 10 mm, 12.5 mm, 15 mm]
  r2: [6 mm, 8 mm, 10 mm, 12.5 mm, 15 mm]
bounds:
  l1: [0.5 m, 1.3 m]
  l2: [0.5 m, 1.3 m]
output: ../systems/rigid_arm_earth_catalogue.yaml
