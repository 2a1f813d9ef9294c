# A measured-torque log of the seven-joint arm (../../models/arm7.xml) as a real collaborative arm
# writes it: torque sensors at the joints that see gravity and the joints' damping and friction
# but not the rotor's inertia, each with its own bias, quantised to 0.01 N m; a data logger at a
# median 1 kHz whose rows are jittered +-30%, 1% of them up to 8.8 ms late, 2% stale copies of
# the row before, and two gaps of 120 ms. The model overstates the real armature and damping (as
# a public model's authors' values do); four links' masses are 5-8% off. `equiv-bench make-log`
# writes it; `equiv-bench identify ../../models/arm7.xml LOG --torque measured` identifies it
# (docs/identify.md, "Measured joint torques").
model: ../../models/arm7.xml
as_built:
  errors:
    body.link2.mass: 0.05
    body.link4.mass: 0.06
    body.link6.mass: -0.05
    body.link7.mass: 0.08
    joint.joint1.armature: -0.5
    joint.joint2.armature: -0.6
    joint.joint3.armature: -0.5
    joint.joint4.armature: -0.4
    joint.joint5.armature: -0.5
    joint.joint6.armature: -0.5
    joint.joint7.armature: -0.5
    joint.joint1.damping: -0.5
    joint.joint2.damping: -0.3
    joint.joint4.damping: -0.6
    joint.joint6.damping: -0.5
    joint.joint3.frictionloss: 0.3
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
duration: 20 s
controller_period: 1 ms
delay: 1 ms
sensors:
  q: {rate: 1 kHz, noise: 2e-5 rad, resolution: 1e-5 rad}
logger:
  rate: 1 kHz
  jitter: 0.3
  late: 0.01
  late_max: 8.8 ms
  stale: 0.02
  gaps: [6 s, 13 s]
  gap: 120 ms
  torque: measured
  friction_seen: true
  torque_noise: 0.05 N*m
  torque_resolution: 0.01 N*m
  torque_bias: [0.3 N*m, -0.5 N*m, 0.2 N*m, 0.4 N*m, -0.1 N*m, 0.05 N*m, 0.02 N*m]
substeps: 4
seed: 5
