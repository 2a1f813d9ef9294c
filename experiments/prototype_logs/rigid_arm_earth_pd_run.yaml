# The same as-built Earth prototype as rigid_arm_earth_excitation.yaml (link 2 +7% in mass,
# -5% in J_yy and J_zz; joint friction the design lacks; commands 2 ms late) running the
# experiment ../rigid_arm_prototype_pd.yaml: the log `equiv-bench predict` maps to the Moon arm.
# Its encoders read at 2 kHz (16 bit, with noise); the PD law reads the latest reading.
as_built:
  errors: {m2: 0.07, J2yy: -0.05, J2zz: -0.05}
  set: {cv1: 0.15 N*m*s, cv2: 0.10 N*m*s, fc1: 0.3 N*m, fc2: 0.2 N*m}
motion:
  experiment: ../rigid_arm_prototype_pd.yaml
delay: 2 ms
sensors:
  q: {rate: 2 kHz, noise: 5e-5 rad, resolution: 9.5874e-5 rad}
  qd: {noise: 2e-3 rad/s}
substeps: 4
seed: 2
