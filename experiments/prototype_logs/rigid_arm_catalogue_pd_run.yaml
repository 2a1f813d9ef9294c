# The same as-built catalogue prototype as rigid_arm_catalogue_excitation.yaml running the
# distorted experiment ../rigid_arm_distorted_pd.yaml: the log `predict` corrects to the Moon arm.
system: ../systems/rigid_arm_earth_catalogue.yaml
as_built:
  errors: {m2: -0.015, J2yy: 0.025, J2zz: 0.025}
  set: {cv1: 0.05 N*m*s, cv2: 0.03 N*m*s, fc1: 0.05 N*m, fc2: 0.03 N*m}
motion:
  experiment: ../rigid_arm_distorted_pd.yaml
delay: 2 ms
sensors:
  q: {rate: 2 kHz, noise: 5e-5 rad, resolution: 9.5874e-5 rad}
  qd: {noise: 2e-3 rad/s}
substeps: 4
seed: 2
