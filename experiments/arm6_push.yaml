# A pushing task (issue 24): the six-joint arm of models/arm6_box.xml lowers its hand, turned
# into a vertical plate, beside a free 1 kg box and sweeps its shoulder pan through it in a fast
# sweep (0.3 s on Earth): struck, the box slides and tumbles some 8 m along the floor. Earth
# (system 1) and the Moon version by the MJCF similitude transform (system 2). A slower push
# (arm6_push_slow.yaml) stays at rounding. Contact makes the motion chaotic after the first touch: an ensemble of runs of
# system 1 perturbed by 1e-14 alone spreads past the tolerance, so the verdict judges what is
# reproducible, the distribution of the task's outcomes (the box's final pose, the contact
# impulse) over perturbed runs of both systems (docs/equivalence.md, "Contact").
name: arm6_push
description: Six-joint arm pushing a free box along the floor, Earth and its scaled Moon version
system1: {model: ../models/arm6_box.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: position_servo
  designed_on: system1
reference:
  min_jerk:
    start: [-1.1, -0.259, 1.174, -0.915, 0, pi/2]
    goal: [1.2, -0.259, 1.174, -0.915, 0, pi/2]
    duration: {system1: 0.3 s}
duration: {system1: 2.3 s}
simulation: {solver_tolerance: 0}
tolerance: 1e-9
expect_equivalent: true
