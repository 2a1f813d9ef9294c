<mujoco model="earth_arm">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.0002155977666205522"/>

  <default>
    <joint solreflimit="0.004311955332411044" solreffriction="0.004311955332411044"/>
    <geom friction="1 0.01390220470405685 0.00027804409408113706" solref="0.004311955332411044"/>
  </default>

  <worldbody>
    <geom name="scene_floor" size="8.34132282243411 8.34132282243411 0.278044094081137" pos="0 0 -2.9194629878519387" type="plane" contype="0" conaffinity="0" rgba="0.35 0.35 0.38 1"/>
    <camera name="side" quat="0.7071067811865476 0.7071067811865475 0 0" pos="0 -8.897411010596384 0"/>
    <light name="scene_light" pos="0 -2.78044094081137 8.34132282243411" dir="0 0.3 -1" type="directional"/>
    <body name="base">
      <geom name="base_geom" size="0.033365291289736435 0.033365291289736435 0.033365291289736435" pos="0 0 -0.033365291289736435" type="box" contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
      <body name="joint1_mass">
        <inertial pos="0 0 0" mass="0.254"/>
        <geom name="joint1_geom" size="0.017794822021192768" contype="0" conaffinity="0" rgba="0.85 0.45 0.1 1"/>
      </body>
      <body name="link1">
        <inertial pos="0.6951102352028425 0 0" mass="1.27" diaginertia="7.2e-05 0.20457818181818188 0.20457818181818188"/>
        <joint name="joint1" armature="0.004909090909090911" axis="0 -1 0"/>
        <geom name="link1_geom" size="0.011121763763245479 0.6951102352028425" pos="0.6951102352028425 0 0" quat="0.7071067811865476 0 -0.7071067811865475 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
        <body name="joint2_mass" pos="1.390220470405685 0 0">
          <inertial pos="0 0 0" mass="0.127"/>
          <geom name="joint2_geom" size="0.017794822021192768" contype="0" conaffinity="0" rgba="0.85 0.45 0.1 1"/>
        </body>
        <body name="link2" pos="1.390220470405685 0 0">
          <inertial pos="0.6951102352028425 0 0" mass="1.27" diaginertia="7.200000000000002e-05 0.20457818181818188 0.20457818181818188"/>
          <joint name="joint2" armature="0.004909090909090911" axis="0 -1 0"/>
          <geom name="link2_geom" size="0.011121763763245479 0.6951102352028425" pos="0.6951102352028425 0 0" quat="0.7071067811865476 0 -0.7071067811865475 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
          <site name="tip" size="0.011121763763245479 0 0" pos="1.390220470405685 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="motor1" joint="joint1" ctrllimited="false"/>
    <general name="motor2" joint="joint2" ctrllimited="false"/>
  </actuator>

  <custom>
    <numeric name="equiv_Omega" data="4.638266971290014"/>
    <text name="equiv_kind" data="rigid_arm"/>
    <text name="equiv_name" data="earth_arm"/>
  </custom>
</mujoco>
