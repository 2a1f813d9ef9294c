# The catalogue-built Earth prototype (../systems/rigid_arm_earth_catalogue.yaml) as built: its
# link 2's J_yy (and J_zz with it) 2.5% heavy, the elbow's rotor inertia 2% light, and joint
# friction the design lacks; 20-bit encoders. A multi-sine excitation for `identify` (docs/distortion.md).
system: ../systems/rigid_arm_earth_catalogue.yaml
as_built:
  errors: {J2yy: 0.025, J2zz: 0.025, Ih2: -0.02}
  set: {cv1: 0.02 N*m*s, cv2: 0.01 N*m*s, fc1: 0.02 N*m, fc2: 0.01 N*m}
motion:
  excitation:
    controller: {kind: pd, gains: {Kp: 400 N*m/rad, Kd: 40 N*m*s/rad}}
    center: [0.6, -0.5]
    amplitude: [1.0, 1.2]
    band: [0.1 Hz, 1.5 Hz]
    components: 5
duration: 20 s
controller_period: 1 ms
sensors:
  q: {rate: 500 Hz, noise: 1e-5 rad, resolution: 5.9921e-6 rad}
  qd: {noise: 5e-4 rad/s}
substeps: 4
seed: 1
