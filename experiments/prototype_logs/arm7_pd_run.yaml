# The same as-built seven-joint prototype as arm7_excitation.yaml running the experiment
# ../arm7_prototype_pd.yaml: the log `equiv-bench predict` maps to the Moon arm.
as_built:
  errors: {body.link4.mass: 0.06, body.link6.mass: -0.05, joint.joint2.damping: 0.4, joint.joint4.frictionloss: -0.3}
  set: {joint.joint2.offset: 2 mrad}
motion:
  experiment: ../arm7_prototype_pd.yaml
delay: 2 ms
sensors:
  q: {rate: 1 kHz, noise: 5e-5 rad, resolution: 1e-5 rad}
substeps: 4
seed: 4
