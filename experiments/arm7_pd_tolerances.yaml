# Manufacturing tolerances on the seven-joint arm of arm7_pd.yaml (models/arm7.xml: the Franka
# Emika Panda's kinematics and link inertials): the Earth prototype (system 1) is built, the
# Moon arm (system 2, the MJCF transform: gravity 1.62 m/s^2, twice the size, eight times the
# mass) is the flight arm it stands for. The same PD law through the arm's own torque motors,
# the same minimum-jerk move from the ready pose. The nominal pair is equivalent to rounding;
# `equiv-bench sensitivity` ranks the arm's fields (each a pi group against the reference mass,
# length and time), `sweep` builds 200 prototypes within the tolerances below, `allocate`
# tightens what the yield needs (docs/tolerances.md). The addresses are those `errors:` takes
# (docs/own_arm.md): a link's mass, one component of a centre of mass, a joint's damping and
# rotor inertia, a motor's gear.
name: arm7_pd_tolerances
description: Seven-joint MJCF arm built within tolerances on seven of its fields, PD through its own motors
system1: {model: ../models/arm7.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: pd
  designed_on: system1
  gains:
    Kp: [300 N*m/rad, 300 N*m/rad, 250 N*m/rad, 250 N*m/rad, 40 N*m/rad, 40 N*m/rad, 20 N*m/rad]
    Kd: [30 N*m*s/rad, 30 N*m*s/rad, 25 N*m*s/rad, 25 N*m*s/rad, 3 N*m*s/rad, 3 N*m*s/rad, 1.5 N*m*s/rad]
reference:
  min_jerk:
    start: [0, -0.785398, 0, -2.356194, 0, 1.570796, 0.785398]
    goal: [0.5, -0.3, 0.3, -1.8, 0.4, 1.9, 0.3]
    duration: {system1: 1.5 s}
duration: {system1: 2.5 s}
tolerance: 1e-3
expect_equivalent: true
tolerances:
  system: system1
  samples: 200
  seed: 1
  budget: 6e-4     # rad: the joint-angle deviation a prototype may have from the Moon arm
  parameters:
    body.link3.mass: {distribution: uniform, relative: 0.02}       # +-2% (65 g of 3.23 kg)
    body.link4.mass: {distribution: uniform, relative: 0.02}
    body.link4.ipos[2]: {distribution: uniform, absolute: 2 mm}    # centre-of-mass offset along the joint axis
    joint.joint2.damping: {distribution: normal, relative: 0.2}    # viscous friction, sigma 20%
    joint.joint2.armature: {distribution: uniform, relative: 0.1}  # rotor inertia through the gearbox
    joint.joint4.frictionloss: {distribution: uniform, absolute: 0.1 N*m}
    actuator.motor2.gear[0]: {distribution: uniform, relative: 0.005}  # torque per command: motor constant and gear ratio
