# A synthetic log of the Earth prototype of Sec. VI.A as built: link 2 is 7% heavier and its
# inertia about the joint axis 5% lower than designed (J2zz moves with J2yy: the same change
# of the mass distribution along the link), and the joints have viscous and Coulomb friction
# the design lacks. A PD law at 1 kHz tracks a multi-sine in both joints (excitation that
# makes every parameter the planar motion sees identifiable); its commands act 2 ms late; a
# 16-bit encoder with noise read at 500 Hz. `equiv-bench make-log` writes it,
# `equiv-bench identify ../systems/rigid_arm_earth.yaml LOG` must find the values below.
system: ../systems/rigid_arm_earth.yaml
as_built:
  errors: {m2: 0.07, J2yy: -0.05, J2zz: -0.05}
  set: {cv1: 0.15 N*m*s, cv2: 0.10 N*m*s, fc1: 0.3 N*m, fc2: 0.2 N*m}
motion:
  excitation:
    controller: {kind: pd, gains: {Kp: 400 N*m/rad, Kd: 40 N*m*s/rad}}
    center: [0.6, -0.5]
    amplitude: [1.0, 1.2]
    band: [0.13 Hz, 1.3 Hz]
    components: 5
duration: 20 s
controller_period: 1 ms
delay: 2 ms
sensors:
  q: {rate: 500 Hz, noise: 5e-5 rad, resolution: 9.5874e-5 rad}
  qd: {noise: 2e-3 rad/s}
substeps: 4
seed: 1
