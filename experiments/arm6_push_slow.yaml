# A slow push (issue 24): the arm of arm6_push.yaml sweeps its lowered hand through the box in
# 1 s instead of 0.3 s and carries it some 0.8 m along the floor. Slow enough that contact does not
# amplify rounding past the tolerance (the floor of 1e-14 perturbations stays near 1e-13): the box
# and the arm agree to rounding on every channel, no outcome test needed. Negative control:
# arm6_push_slow_friction.yaml.
name: arm6_push_slow
description: Six-joint arm pushing a free box slowly along the floor (not chaotic), Earth and its scaled Moon version
system1: {model: ../models/arm6_box.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: position_servo
  designed_on: system1
reference:
  min_jerk:
    start: [-1.1, -0.259, 1.174, -0.915, 0, pi/2]
    goal: [0.9, -0.259, 1.174, -0.915, 0, pi/2]
    duration: {system1: 1 s}
duration: {system1: 2.5 s}
simulation: {solver_tolerance: 0}
tolerance: 1e-9
expect_equivalent: true
