<mujoco model="moon_link">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.0010984558949590137" gravity="0 0 -1.635"/>

  <statistic extent="11.404534585376881" center="2.8511336463442203 0 0"/>

  <default>
    <joint solreflimit="0.11698479175710087" solreffriction="0.11698479175710087"/>
    <geom contype="0" conaffinity="0" friction="1 0.028511336463442203 0.0005702267292688441" solref="0.11698479175710087"/>
    <site size="0.028511336463442203 0.028511336463442203 0.028511336463442203"/>
  </default>

  <worldbody>
    <geom name="floor" size="11.404534585376881 11.404534585376881 0.5702267292688441" pos="2.8511336463442203 0 -5.132040563419596" type="plane" rgba="0.85 0.85 0.8 1"/>
    <camera name="side" quat="0.7071067811865476 0.7071067811865475 0 0" ipd="0.38775417590281397" pos="2.8511336463442203 -13.685441502452257 1.4255668231721101"/>
    <light name="light" castshadow="false" pos="2.8511336463442203 -5.702267292688441 11.404534585376881" dir="0 0.5 -1" bulbradius="0.114045344" range="57.022675"/>
    <body name="hub">
      <inertial pos="0.20528162253678386 0 0" mass="0.665087724875409" diaginertia="0.0003604315702245107 0.009522602085331571 0.009522602085331571"/>
      <joint name="joint1" armature="556.2215589884426"/>
      <joint name="joint2" armature="556.2215589884426" axis="0 -1 0"/>
      <geom name="hub_geom" size="0.11404534585376881 0.08553400939032661" type="cylinder" rgba="0.3 0.3 0.35 1"/>
      <geom name="seg0_geom" size="0.20528162253678386 0.028511336463442203 0.028511336463442203" pos="0.20528162253678386 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
      <body name="seg1" pos="0.41056324507356773 0 0">
        <inertial pos="0.5702267292688441 0 0" mass="1.847465902431692" diaginertia="0.0010011988061791966 0.20074036063892892 0.20074036063892892"/>
        <joint name="bend1_z" stiffness="11127.315131800182"/>
        <joint name="bend1_y" stiffness="11127.315131800182" axis="0 -1 0"/>
        <geom name="seg1_geom" size="0.5702267292688441 0.028511336463442203 0.028511336463442203" pos="0.5702267292688441 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
        <body name="seg2" pos="1.1404534585376882 0 0">
          <inertial pos="0.5702267292688441 0 0" mass="1.847465902431692" diaginertia="0.0010011988061791966 0.20074036063892892 0.20074036063892892"/>
          <joint name="bend2_z" stiffness="9152.095191860059"/>
          <joint name="bend2_y" stiffness="9152.095191860059" axis="0 -1 0"/>
          <geom name="seg2_geom" size="0.5702267292688441 0.028511336463442203 0.028511336463442203" pos="0.5702267292688441 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
          <body name="seg3" pos="1.1404534585376882 0 0">
            <inertial pos="0.5702267292688441 0 0" mass="1.847465902431692" diaginertia="0.0010011988061791966 0.20074036063892892 0.20074036063892892"/>
            <joint name="bend3_z" stiffness="9362.04612112142"/>
            <joint name="bend3_y" stiffness="9362.04612112142" axis="0 -1 0"/>
            <geom name="seg3_geom" size="0.5702267292688441 0.028511336463442203 0.028511336463442203" pos="0.5702267292688441 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
            <body name="seg4" pos="1.1404534585376882 0 0">
              <inertial pos="0.5702267292688441 0 0" mass="1.847465902431692" diaginertia="0.0010011988061791966 0.20074036063892892 0.20074036063892892"/>
              <joint name="bend4_z" stiffness="9400.690003606453"/>
              <joint name="bend4_y" stiffness="9400.690003606453" axis="0 -1 0"/>
              <geom name="seg4_geom" size="0.5702267292688441 0.028511336463442203 0.028511336463442203" pos="0.5702267292688441 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
              <body name="seg5" pos="1.1404534585376882 0 0">
                <inertial pos="0.3649451067320602 0 0" mass="1.1823781775562827" diaginertia="0.0006407672359546857 0.052812035587385196 0.052812035587385196"/>
                <joint name="bend5_z" stiffness="9269.755347949087"/>
                <joint name="bend5_y" stiffness="9269.755347949087" axis="0 -1 0"/>
                <geom name="seg5_geom" size="0.3649451067320602 0.028511336463442203 0.028511336463442203" pos="0.3649451067320602 0 0" type="box" rgba="0.75 0.75 0.8 1"/>
                <site name="tip" pos="0.7298902134641204 0 0" rgba="0.9 0.2 0.2 1"/>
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
    <numeric name="equiv_Omega" size="1" data="0.17096239348381811"/>
    <numeric name="equiv_l" size="1" data="5.702267292688441"/>
    <numeric name="equiv_rho" size="1" data="1.6199397604533103"/>
    <numeric name="equiv_E" size="1" data="12100000000"/>
    <numeric name="equiv_Ix" size="1" data="8.810672077640649e-07"/>
    <numeric name="equiv_Iy" size="1" data="8.810672077640649e-07"/>
    <numeric name="equiv_Ih1" size="1" data="556.2215589884426"/>
    <numeric name="equiv_Ih2" size="1" data="556.2215589884426"/>
    <numeric name="equiv_jx" size="1" data="0.0008778953658161142"/>
    <numeric name="equiv_eta" size="1" data="0"/>
    <numeric name="equiv_segments" size="1" data="5"/>
    <text name="equiv_kind" data="flexible_link"/>
    <text name="equiv_name" data="moon_link"/>
    <text name="equiv_discretisation" data="modal"/>
    <text name="equiv_layout" data="modal"/>
  </custom>
</mujoco>
