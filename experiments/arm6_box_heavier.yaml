# Contact without a push (issue 24): the six-joint arm of models/arm6.xml on a floor beside a
# free 1 kg box (models/arm6_box.xml). The box falls 1 cm, lands and settles while the arm moves
# away from it through its own position servos: Earth (system 1) and the Moon version by the
# MJCF similitude transform (system 2). The box is a channel of the verdict (its position by the
# length scale, its orientation as an angle, its velocities), and the contact forces are reported.
# The solver runs to its last iteration (simulation.solver_tolerance: 0): its stopping test is
# not scale-invariant (docs/equivalence.md, "Contact").
name: arm6_box_heavier
description: "The Moon box 20% heavier: still equivalent (a fall and its landing do not depend on mass)"
system1: {model: ../models/arm6_box.xml}
system2:
  scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}
  errors: {geom.box_geom.mass: 0.20}   # the Moon box 20% heavier: a free fall and soft contacts do not depend on mass
controller:
  kind: position_servo
  designed_on: system1
reference:
  min_jerk: {start: [0, 0, 0, 0, 0, 0], goal: [0.8, 0.5, -1.0, 0.6, -0.7, 1.0], duration: {system1: 1 s}}
duration: {system1: 2 s}
simulation: {solver_tolerance: 0}
tolerance: 1e-9
expect_equivalent: true
