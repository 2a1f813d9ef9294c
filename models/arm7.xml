<!--
  A seven-joint collaborative arm for experiments on a model of one's own: the kinematics of the
  Franka Emika Panda (its published modified Denavit-Hartenberg parameters: d1 = 0.333 m,
  d3 = 0.316 m, a4 = 0.0825 m, a5 = -0.0825 m, d5 = 0.384 m, a7 = 0.088 m, flange 0.107 m) and
  its link masses, centres of mass and inertia tensors as published by Gaz, Cognetti, Oliva,
  Robuffo Giordano and De Luca, "Dynamic identification of the Franka Emika Panda robot with
  retrieval of feasible parameters using penalty-based optimization" (IEEE RA-L, 2019), each in
  its link's DH frame about the centre of mass. Joint ranges and torque limits are the
  manufacturer's (87 N m on joints 1-4, 12 N m on 5-7). Rotor inertia (armature), viscous
  damping and Coulomb friction (frictionloss) per joint are values of this model, of the
  magnitude such drives have. Capsule links (visual only: no contacts, no meshes), one plain
  torque motor per joint (gear 1, ctrl = torque), a flange site and a keyframe at the usual
  ready pose. SI units, 16.06 kg of links.
-->
<mujoco model="arm7">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <default>
    <geom type="capsule" contype="0" conaffinity="0" rgba="0.85 0.85 0.88 1"/>
    <joint type="hinge" axis="0 0 1"/>
    <default class="large">
      <joint armature="0.12" damping="0.6" frictionloss="0.4"/>
      <motor gear="1" ctrlrange="-87 87"/>
    </default>
    <default class="small">
      <joint armature="0.04" damping="0.2" frictionloss="0.15"/>
      <motor gear="1" ctrlrange="-12 12"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 -1 3" dir="0 0.3 -1" directional="true"/>
    <camera name="side" pos="0.2 -2.4 0.7" xyaxes="1 0 0 0 0 1"/>
    <geom name="base" type="cylinder" size="0.08 0.05" pos="0 0 0.05" rgba="0.3 0.3 0.3 1"/>
    <body name="link1" pos="0 0 0.333">
      <joint name="joint1" class="large" range="-2.8973 2.8973"/>
      <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684"
                fullinertia="0.70337 0.70661 0.0091170 -0.00013900 0.0067720 0.019169"/>
      <geom name="link1_geom" fromto="0 0 -0.233 0 0 0" size="0.06"/>
      <body name="link2" quat="0.70710678 -0.70710678 0 0">
        <joint name="joint2" class="large" range="-1.7628 1.7628"/>
        <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926"
                  fullinertia="0.0079620 0.028110 0.025995 -0.003925 0.010254 0.000704"/>
        <geom name="link2_geom" fromto="0 0 0 0 -0.316 0" size="0.06"/>
        <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
          <joint name="joint3" class="large" range="-2.8973 2.8973"/>
          <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604"
                    fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
          <geom name="link3_geom" fromto="0 0 -0.1 0.0825 0 0" size="0.055"/>
          <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
            <joint name="joint4" class="large" range="-3.0718 -0.0698"/>
            <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895"
                      fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
            <geom name="link4_geom" fromto="0 0 0 -0.0825 0.384 0" size="0.055"/>
            <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
              <joint name="joint5" class="small" range="-2.8973 2.8973"/>
              <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946"
                        fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
              <geom name="link5_geom" fromto="0 0 -0.25 0 0 0" size="0.05"/>
              <body name="link6" quat="0.70710678 0.70710678 0 0">
                <joint name="joint6" class="small" range="-0.0175 3.7525"/>
                <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555"
                          fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                <geom name="link6_geom" fromto="0 0 0 0.088 0 0" size="0.045"/>
                <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                  <joint name="joint7" class="small" range="-2.8973 2.8973"/>
                  <inertial pos="0.010517 -0.004252 0.061597" mass="0.735522"
                            fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                  <geom name="link7_geom" fromto="0 0 0 0 0 0.107" size="0.04"/>
                  <site name="flange" pos="0 0 0.107" size="0.01"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" joint="joint1" class="large"/>
    <motor name="motor2" joint="joint2" class="large"/>
    <motor name="motor3" joint="joint3" class="large"/>
    <motor name="motor4" joint="joint4" class="large"/>
    <motor name="motor5" joint="joint5" class="small"/>
    <motor name="motor6" joint="joint6" class="small"/>
    <motor name="motor7" joint="joint7" class="small"/>
  </actuator>

  <keyframe>
    <key name="ready" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398"/>
  </keyframe>
</mujoco>
