# The same as-built real-time prototype as rigid_arm_realtime_excitation.yaml running the
# distorted experiment ../rigid_arm_realtime_pd.yaml: the log `predict` corrects to the Moon arm.
as_built:
  errors: {J2yy: 0.025, J2zz: 0.025, Ih2: -0.02}
  set: {cv1: 0.02 N*m*s, cv2: 0.01 N*m*s, fc1: 0.02 N*m, fc2: 0.01 N*m}
motion:
  experiment: ../rigid_arm_realtime_pd.yaml
sensors:
  q: {rate: 2 kHz, noise: 1e-5 rad, resolution: 5.9921e-6 rad}
  qd: {noise: 5e-4 rad/s}
substeps: 4
seed: 2
