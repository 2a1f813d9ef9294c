<!--
  A pick-and-place arm with a simple two-finger gripper, for experiments with contact: a pan
  joint on a 0.3 m pedestal, a 0.5 m link that tilts (lift), a wrist that keeps the gripper
  vertical, and two fingers that swing towards each other, each with its own position servo.
  Only the finger pads, the floor and the box collide. A free 0.2 kg box (4 cm cube, friction 1)
  waits on the floor under the gripper (experiments/gripper_pick_place*.yaml: approach, grasp,
  lift, carry, lower, release). Written by hand in SI units; equiv-bench scales it with the
  MJCF transform.
-->
<mujoco model="gripper_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81"/>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
    <joint type="hinge" range="-3.0 3.0" damping="0.5" armature="0.05"/>
    <position kp="300" kv="30" ctrlrange="-3.0 3.0"/>
    <default class="finger">
      <joint damping="0.02" armature="0.001" range="-0.6 0.6"/>
      <position kp="5" kv="0.1" ctrlrange="-0.6 0.6"/>
      <geom type="box" rgba="0.85 0.55 0.2 1"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 -1 3" dir="0 0.3 -1" directional="true"/>
    <camera name="side" pos="0.2 -1.3 0.9" xyaxes="1 0 0 0 0.56 0.83"/>
    <geom name="floor" type="plane" size="2 2 0.1" contype="1" conaffinity="1" rgba="0.6 0.65 0.7 1"/>
    <geom name="pedestal" type="cylinder" size="0.05 0.14" pos="0 0 0.14" rgba="0.3 0.3 0.3 1"/>
    <body name="turret" pos="0 0 0.3">
      <joint name="pan" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="2.0" diaginertia="0.004 0.004 0.004"/>
      <geom name="turret_geom" type="sphere" size="0.05"/>
      <body name="link">
        <joint name="lift" axis="0 1 0"/>
        <inertial pos="0.25 0 0" mass="1.0" diaginertia="0.001 0.021 0.021"/>
        <geom name="link_geom" type="capsule" fromto="0 0 0 0.5 0 0" size="0.02"/>
        <body name="gripper" pos="0.5 0 0">
          <joint name="wrist" axis="0 1 0" damping="0.1" armature="0.01"/>
          <inertial pos="0 0 -0.01" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
          <geom name="palm" type="box" pos="0 0 -0.005" size="0.02 0.045 0.008"/>
          <body name="finger_left" pos="0 0.035 -0.01">
            <joint name="finger_left" class="finger" axis="1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.02" diaginertia="0.00002 0.00002 0.000002"/>
            <geom name="finger_left_bar" type="box" pos="0 0 -0.03" size="0.006 0.003 0.03" contype="0" conaffinity="0"/>
            <geom name="pad_left" class="finger" pos="0 0 -0.065" size="0.015 0.006 0.015" contype="1" conaffinity="1" friction="1 0.005 0.0001"/>
          </body>
          <body name="finger_right" pos="0 -0.035 -0.01">
            <joint name="finger_right" class="finger" axis="1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.02" diaginertia="0.00002 0.00002 0.000002"/>
            <geom name="finger_right_bar" type="box" pos="0 0 -0.03" size="0.006 0.003 0.03" contype="0" conaffinity="0"/>
            <geom name="pad_right" class="finger" pos="0 0 -0.065" size="0.015 0.006 0.015" contype="1" conaffinity="1" friction="1 0.005 0.0001"/>
          </body>
          <site name="tip" pos="0 0 -0.075" size="0.005"/>
        </body>
      </body>
    </body>
    <body name="box" pos="0.457 0 0.0201">
      <freejoint name="box_free"/>
      <geom name="box_geom" type="box" size="0.02 0.02 0.02" mass="0.2" contype="1" conaffinity="1" friction="1 0.005 0.0001" rgba="0.2 0.5 0.85 1"/>
    </body>
  </worldbody>

  <actuator>
    <position name="pan_servo" joint="pan"/>
    <position name="lift_servo" joint="lift"/>
    <position name="wrist_servo" joint="wrist" kp="50" kv="3"/>
    <position name="finger_left_servo" joint="finger_left" class="finger"/>
    <position name="finger_right_servo" joint="finger_right" class="finger"/>
  </actuator>
</mujoco>
