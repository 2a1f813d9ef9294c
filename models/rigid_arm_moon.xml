<mujoco model="moon_arm">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.001" gravity="0 0 -1.64"/>

  <default>
    <geom friction="1 0.05 0.001"/>
  </default>

  <worldbody>
    <geom name="scene_floor" size="30 30 1" pos="0 0 -10.5" type="plane" contype="0" conaffinity="0" rgba="0.35 0.35 0.38 1"/>
    <camera name="side" quat="0.7071067811865476 0.7071067811865475 0 0" pos="0 -32 0"/>
    <light name="scene_light" pos="0 -10 30" dir="0 0.3 -1" type="directional"/>
    <body name="base">
      <geom name="base_geom" size="0.12 0.12 0.12" pos="0 0 -0.12" type="box" contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
      <body name="joint1_mass">
        <inertial pos="0 0 0" mass="12"/>
        <geom name="joint1_geom" size="0.064" contype="0" conaffinity="0" rgba="0.85 0.45 0.1 1"/>
      </body>
      <body name="link1">
        <inertial pos="2.5 0 0" mass="60" diaginertia="0.044 125.02 125.02"/>
        <joint name="joint1" armature="3" axis="0 -1 0"/>
        <geom name="link1_geom" size="0.04 2.5" pos="2.5 0 0" quat="0.7071067811865476 0 -0.7071067811865475 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
        <body name="joint2_mass" pos="5 0 0">
          <inertial pos="0 0 0" mass="6"/>
          <geom name="joint2_geom" size="0.064" contype="0" conaffinity="0" rgba="0.85 0.45 0.1 1"/>
        </body>
        <body name="link2" pos="5 0 0">
          <inertial pos="2.5 0 0" mass="60" diaginertia="0.044 125.02 125.02"/>
          <joint name="joint2" armature="3" axis="0 -1 0"/>
          <geom name="link2_geom" size="0.04 2.5" pos="2.5 0 0" quat="0.7071067811865476 0 -0.7071067811865475 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
          <site name="tip" size="0.04 0 0" pos="5 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="motor1" joint="joint1" ctrllimited="false"/>
    <general name="motor2" joint="joint2" ctrllimited="false"/>
  </actuator>

  <custom>
    <numeric name="equiv_Omega" data="1"/>
    <text name="equiv_kind" data="rigid_arm"/>
    <text name="equiv_name" data="moon_arm"/>
  </custom>
</mujoco>
