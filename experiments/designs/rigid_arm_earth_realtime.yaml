# A real-time Earth prototype of the Moon arm (time scale 1: one second on Earth is one on the
# Moon, as hardware-in-the-loop tests of the flight software need). Under Earth gravity an exact
# prototype would then need links of 5 m x 9.81 / 1.64 = 29.9 m; here they are at most 1.3 m,
# the motors from the three sizes of the catalogue design: Pi_g and the lengths cannot all match.
# `equiv-bench design rigid_arm_earth_realtime.yaml --experiment ../rigid_arm_realtime_pd.yaml`
system: ../systems/rigid_arm_moon.yaml
name: earth_arm_realtime
description: Real-time Earth prototype of the Moon arm (time scale 1), catalogue motors, links at most 1.3 m
fix:
  g: 9.81 m/s^2
  m1: 1.27 kg
scales: {time: 1}
choose:
  M1: [0.1 kg, 0.15 kg, 0.3 kg]
  M2: [0.1 kg, 0.15 kg, 0.3 kg]
bounds:
  l1: [0.5 m, 1.3 m]
  l2: [0.5 m, 1.3 m]
output: ../systems/rigid_arm_earth_realtime.yaml
