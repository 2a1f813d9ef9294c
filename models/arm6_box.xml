<!--
  The six-joint arm of models/arm6.xml in a scene with contact: a floor and a free 1 kg box
  (10 cm cube, friction 0.6) within the hand's reach. Only the hand (and the box, the floor)
  collide; the links do not. The box starts 1 cm above the floor, falls and settles; a sweep of
  the shoulder pan with the hand lowered pushes it (experiments/arm6_box_*.yaml,
  experiments/arm6_push*.yaml). Written by hand in SI units; equiv-bench scales it with the MJCF
  transform.
-->
<mujoco model="arm6_box">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <default>
    <geom type="capsule" contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
    <joint type="hinge" range="-3.0 3.0"/>
    <default class="large">
      <joint damping="4.0" armature="0.20"/>
      <position kp="600" kv="60" ctrlrange="-3.0 3.0"/>
    </default>
    <default class="medium">
      <joint damping="2.0" armature="0.08"/>
      <position kp="250" kv="20" ctrlrange="-3.0 3.0"/>
    </default>
    <default class="small">
      <joint damping="0.5" armature="0.02"/>
      <position kp="50" kv="4" ctrlrange="-3.0 3.0"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 -1 3" dir="0 0.3 -1" directional="true"/>
    <camera name="side" pos="0.4 -2.2 1.5" xyaxes="1 0 0 0 0.56 0.83"/>
    <geom name="floor" type="plane" size="3 3 0.1" contype="1" conaffinity="1" rgba="0.6 0.65 0.7 1"/>
    <geom name="base" type="cylinder" size="0.09 0.05" pos="0 0 0.05" rgba="0.3 0.3 0.3 1"/>
    <body name="shoulder" pos="0 0 0.12">
      <joint name="shoulder_pan" class="large" axis="0 0 1"/>
      <inertial pos="0 0 0.05" mass="4.0" diaginertia="0.012 0.012 0.010"/>
      <geom name="shoulder_geom" fromto="0 0 0 0 0 0.1" size="0.07"/>
      <body name="upper_arm" pos="0 0 0.1">
        <joint name="shoulder_lift" class="large" axis="0 1 0"/>
        <inertial pos="0.2 0 0" mass="5.0" diaginertia="0.010 0.075 0.075"/>
        <geom name="upper_arm_geom" fromto="0 0 0 0.4 0 0" size="0.06"/>
        <body name="forearm" pos="0.4 0 0">
          <joint name="elbow" class="medium" axis="0 1 0"/>
          <inertial pos="0.175 0 0" mass="3.0" diaginertia="0.004 0.034 0.034"/>
          <geom name="forearm_geom" fromto="0 0 0 0.35 0 0" size="0.05"/>
          <body name="wrist1" pos="0.35 0 0">
            <joint name="wrist_1" class="small" axis="0 1 0"/>
            <inertial pos="0.05 0 0" mass="1.5" diaginertia="0.0015 0.0020 0.0020"/>
            <geom name="wrist1_geom" fromto="0 0 0 0.1 0 0" size="0.04"/>
            <body name="wrist2" pos="0.1 0 0">
              <joint name="wrist_2" class="small" axis="0 0 1"/>
              <inertial pos="0.04 0 0" mass="1.0" diaginertia="0.0008 0.0010 0.0010"/>
              <geom name="wrist2_geom" fromto="0 0 0 0.08 0 0" size="0.035"/>
              <body name="hand" pos="0.08 0 0">
                <joint name="wrist_3" class="small" axis="1 0 0"/>
                <inertial pos="0.06 0 0" mass="1.2" diaginertia="0.0010 0.0016 0.0016"/>
                <geom name="hand_geom" type="box" pos="0.06 0 0" size="0.06 0.04 0.02" contype="1" conaffinity="1" friction="0.6 0.005 0.0001" rgba="0.85 0.55 0.2 1"/>
                <site name="tip" pos="0.12 0 0" size="0.01"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="box" pos="0.75 -0.45 0.06">
      <freejoint name="box_free"/>
      <geom name="box_geom" type="box" size="0.05 0.05 0.05" mass="1.0" contype="1" conaffinity="1" friction="0.6 0.005 0.0001" rgba="0.2 0.5 0.85 1"/>
    </body>
  </worldbody>

  <actuator>
    <position name="shoulder_pan_servo" joint="shoulder_pan" class="large"/>
    <position name="shoulder_lift_servo" joint="shoulder_lift" class="large"/>
    <position name="elbow_servo" joint="elbow" class="medium"/>
    <position name="wrist_1_servo" joint="wrist_1" class="small"/>
    <position name="wrist_2_servo" joint="wrist_2" class="small"/>
    <position name="wrist_3_servo" joint="wrist_3" class="small"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0.3 -0.6 0.3 0 0 0.75 -0.45 0.06 1 0 0 0" ctrl="0 0.3 -0.6 0.3 0 0"/>
    <key name="push" qpos="-1.1 -0.259 1.174 -0.915 0 1.5707963267948966 0.75 -0.45 0.06 1 0 0 0" ctrl="-1.1 -0.259 1.174 -0.915 0 1.5707963267948966"/>
  </keyframe>
</mujoco>
