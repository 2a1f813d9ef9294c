# A pick-and-place task (issue 24): the gripper arm of models/gripper_arm.xml (pan, lift, wrist,
# two fingers, each its own position servo) descends over a free 0.2 kg box, closes its fingers
# on it, lifts it, carries it a quarter turn away, lowers it and lets go: a minimum-jerk move
# through five via points. Earth (system 1) and the Moon version by the MJCF similitude
# transform (system 2). The box is a channel of the verdict, the contact forces are reported,
# and the rounding floor decides whether the motion is chaotic (docs/equivalence.md, "Contact").
name: gripper_pick_place
description: Two-finger gripper picks a box up, carries and places it, Earth and its scaled Moon version
system1: {model: ../models/gripper_arm.xml}
system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}
controller:
  kind: position_servo
  designed_on: system1
reference:
  min_jerk:
    #       pan   lift    wrist  left   right
    start: [0,    0.27,  -0.27,  0,     0]      # open, above the box
    via:
      - [0,    0.418, -0.418,  0,     0]        # down around it
      - [0,    0.418, -0.418, -0.25,  0.25]     # grasp
      - [0,    0.25,  -0.25,  -0.25,  0.25]     # lift
      - [1.2,  0.25,  -0.25,  -0.25,  0.25]     # carry
      - [1.2,  0.41,  -0.41,  -0.25,  0.25]     # lower
    goal:  [1.2,  0.41,  -0.41,   0,     0]      # let go
    duration: {system1: 3 s}
duration: {system1: 3.5 s}
simulation: {solver_tolerance: 0}
tolerance: 1e-9
expect_equivalent: true
