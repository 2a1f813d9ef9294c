<mujoco model="earth_link">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.00018779464893860253"/>

  <statistic extent="2" center="0.5 0 0"/>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <worldbody>
    <geom name="floor" size="2 2 0.1" pos="0.5 0 -0.9" type="plane" rgba="0.85 0.85 0.8 1"/>
    <camera name="side" quat="0.7071067811865476 0.7071067811865475 0 0" pos="0.5 -2.4 0.25"/>
    <light name="light" castshadow="false" pos="0.5 -1 2" dir="0 0.5 -1"/>
    <body name="hub">
      <inertial pos="0.036 0 0" mass="0.01944" diaginertia="3.24e-07 8.560079999999998e-06 8.560079999999998e-06"/>
      <joint name="joint1" armature="0.5"/>
      <joint name="joint2" armature="0.5" axis="0 -1 0"/>
      <geom name="hub_geom" size="0.02 0.015" type="cylinder" rgba="0.3 0.3 0.35 1"/>
      <geom name="seg0_geom" size="0.036 0.005 0.005" pos="0.036 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
      <body name="seg1" pos="0.072 0 0">
        <inertial pos="0.1 0 0" mass="0.054000000000000006" diaginertia="9.000000000000001e-07 0.00018045000000000005 0.00018045000000000005"/>
        <joint name="bend1_z" stiffness="342.2247345836134"/>
        <joint name="bend1_y" stiffness="342.2247345836134" axis="0 -1 0"/>
        <geom name="seg1_geom" size="0.1 0.005 0.005" pos="0.1 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
        <body name="seg2" pos="0.2 0 0">
          <inertial pos="0.1 0 0" mass="0.054000000000000006" diaginertia="9.000000000000001e-07 0.00018045000000000005 0.00018045000000000005"/>
          <joint name="bend2_z" stiffness="281.4761072927"/>
          <joint name="bend2_y" stiffness="281.4761072927" axis="0 -1 0"/>
          <geom name="seg2_geom" size="0.1 0.005 0.005" pos="0.1 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
          <body name="seg3" pos="0.2 0 0">
            <inertial pos="0.1 0 0" mass="0.054000000000000006" diaginertia="9.000000000000001e-07 0.00018045000000000005 0.00018045000000000005"/>
            <joint name="bend3_z" stiffness="287.9332265699922"/>
            <joint name="bend3_y" stiffness="287.9332265699922" axis="0 -1 0"/>
            <geom name="seg3_geom" size="0.1 0.005 0.005" pos="0.1 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
            <body name="seg4" pos="0.2 0 0">
              <inertial pos="0.1 0 0" mass="0.054000000000000006" diaginertia="9.000000000000001e-07 0.00018045000000000005 0.00018045000000000005"/>
              <joint name="bend4_z" stiffness="289.1217336150498"/>
              <joint name="bend4_y" stiffness="289.1217336150498" axis="0 -1 0"/>
              <geom name="seg4_geom" size="0.1 0.005 0.005" pos="0.1 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
              <body name="seg5" pos="0.2 0 0">
                <inertial pos="0.064 0 0" mass="0.03456" diaginertia="5.760000000000001e-07 4.747392000000001e-05 4.747392000000001e-05"/>
                <joint name="bend5_z" stiffness="285.0947893567641"/>
                <joint name="bend5_y" stiffness="285.0947893567641" axis="0 -1 0"/>
                <geom name="seg5_geom" size="0.064 0.005 0.005" pos="0.064 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
                <site name="tip" pos="0.128 0 0" rgba="0.9 0.2 0.2 1"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="motor1" joint="joint1" ctrllimited="false"/>
    <general name="motor2" joint="joint2" ctrllimited="false"/>
  </actuator>

  <custom>
    <numeric name="equiv_Omega" size="1" data="1"/>
    <numeric name="equiv_l" size="1" data="1"/>
    <numeric name="equiv_rho" size="1" data="0.27"/>
    <numeric name="equiv_E" size="1" data="69000000000"/>
    <numeric name="equiv_Ix" size="1" data="8.333333333333334e-10"/>
    <numeric name="equiv_Iy" size="1" data="8.333333333333334e-10"/>
    <numeric name="equiv_Ih1" size="1" data="0.5"/>
    <numeric name="equiv_Ih2" size="1" data="0.5"/>
    <numeric name="equiv_jx" size="1" data="4.5e-06"/>
    <numeric name="equiv_eta" size="1" data="0"/>
    <numeric name="equiv_segments" size="1" data="5"/>
    <text name="equiv_kind" data="flexible_link"/>
    <text name="equiv_name" data="earth_link"/>
    <text name="equiv_discretisation" data="modal"/>
    <text name="equiv_layout" data="modal"/>
  </custom>
</mujoco>
