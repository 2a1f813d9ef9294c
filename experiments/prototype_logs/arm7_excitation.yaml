# A synthetic log of the seven-joint Earth prototype (../../models/arm7.xml) as built: link 4 is
# 6% heavier and link 6 5% lighter than designed, joint 2's damping 40% higher and joint 4's
# Coulomb friction 30% lower, and joint 2's encoder is zeroed 2 mrad off. A PD law at 1 kHz
# tracks a multi-sine in every joint; its commands act 2 ms late; the encoders are read at
# 500 Hz with noise. `equiv-bench make-log` writes it; `equiv-bench identify
# ../../models/arm7.xml LOG` must find these values (docs/identify.md).
model: ../../models/arm7.xml
as_built:
  errors: {body.link4.mass: 0.06, body.link6.mass: -0.05, joint.joint2.damping: 0.4, joint.joint4.frictionloss: -0.3}
  set: {joint.joint2.offset: 2 mrad}
motion:
  excitation:
    controller:
      kind: pd
      gains:
        Kp: [300 N*m/rad, 300 N*m/rad, 250 N*m/rad, 250 N*m/rad, 40 N*m/rad, 40 N*m/rad, 20 N*m/rad]
        Kd: [30 N*m*s/rad, 30 N*m*s/rad, 25 N*m*s/rad, 25 N*m*s/rad, 3 N*m*s/rad, 3 N*m*s/rad, 1.5 N*m*s/rad]
    center: [0, -0.5, 0, -2.0, 0, 1.6, 0.5]
    amplitude: [0.6, 0.5, 0.6, 0.5, 0.6, 0.5, 0.6]
    band: [0.15 Hz, 1.2 Hz]
    components: 5
duration: 10 s
controller_period: 1 ms
delay: 2 ms
sensors:
  q: {rate: 500 Hz, noise: 5e-5 rad, resolution: 1e-5 rad}
substeps: 4
seed: 3
