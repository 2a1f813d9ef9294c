<mujoco model="arm7_moon">
  <compiler autolimits="true" angle="radian">
    <lengthrange timeconst="3.48010216963685" timestep="0.0348010216963685" inttotal="34.8010216963685" interval="6.9602043392737"/>
  </compiler>

  <option timestep="0.00348010216963685" ccd_tolerance="2e-06" sleep_tolerance="0.0005746957711326909" gravity="0 0 -1.62" o_solref="0.069602043392737" o_solimp="0.9 0.95 0.002" o_friction="1 1 0.01 0.0002 0.0002" integrator="implicitfast"/>

  <visual>
    <global ipd="0.136"/>
    <map stiffness="8.256881" stiffnessrot="41.284405" force="0.060555555" torque="0.6055556"/>
  </visual>

  <default>
    <mesh scale="2 2 2"/>
    <joint solreflimit="0.069602043392737" solreffriction="0.069602043392737"/>
    <geom type="capsule" contype="0" conaffinity="0" friction="1 0.01 0.0002" solref="0.069602043392737" solimp="0.9 0.95 0.002" rgba="0.85 0.85 0.88 1"/>
    <site size="0.01 0.01 0.01"/>
    <camera ipd="0.136"/>
    <light bulbradius="0.04" range="20"/>
    <pair friction="1 1 0.01 0.0002 0.0002" solref="0.069602043392737" solimp="0.9 0.95 0.002"/>

    <equality solref="0.069602043392737" solimp="0.9 0.95 0.002"/>

    <tendon solreflimit="0.069602043392737" solimplimit="0.9 0.95 0.002" solreffriction="0.069602043392737" solimpfriction="0.9 0.95 0.002" width="0.006"/>
    <default class="large">
      <joint armature="3.84" damping="5.517079402873832" frictionloss="1.0568807339449542"/>
      <general ctrlrange="-229.87155963302754 229.87155963302754"/>
    </default>
    <default class="small">
      <joint armature="1.28" damping="1.8390264676246109" frictionloss="0.3963302752293578"/>
      <general ctrlrange="-31.706422018348626 31.706422018348626"/>
    </default>
  </default>

  <worldbody>
    <geom name="base" size="0.16 0.1" pos="0 0 0.1" type="cylinder" rgba="0.3 0.3 0.3 1"/>
    <camera name="side" quat="0.7071067811865476 0.7071067811865475 0 0" pos="0.4 -4.8 1.4"/>
    <light name="top" pos="0 -2 6" dir="0 0.3 -1" type="directional"/>
    <body name="link1" pos="0 0 0.666">
      <inertial pos="0.00775 0.004162 -0.09524" quat="0.7115491591649379 0.0063435381667687665 -0.013112159869966214 0.7024853200450121" mass="39.765472" diaginertia="22.628384463635246 22.50993373548343 0.27278580088137927"/>
      <joint name="joint1" class="large" range="-2.8973 2.8973"/>
      <geom name="link1_geom" size="0.12 0.233" pos="0 0 -0.233" quat="6.123233995736766e-17 1 0 0"/>
      <body name="link2" quat="0.7071067811865476 -0.7071067811865476 0 0">
        <inertial pos="-0.006282 -0.05744 0.00699" quat="-0.16817480284289127 0.8283658833137916 -0.1228775526580429 0.5200272166947526" mass="5.175408" diaginertia="0.9930445620856533 0.905603421978684 0.08749601593566461"/>
        <joint name="joint2" class="large" range="-1.7628 1.7628"/>
        <geom name="link2_geom" size="0.12 0.316" pos="0 -0.316 0" quat="0.7071067811865476 -0.7071067811865475 0 0"/>
        <body name="link3" pos="0 -0.632 0" quat="0.7071067811865476 0.7071067811865476 0 0">
          <inertial pos="0.055036 0.078504 -0.133004" quat="0.6627688154510456 -0.006783331530300737 0.2520531687823756 0.7050962230686904" mass="25.828832" diaginertia="1.3280444252355383 1.3273362326612985 0.039883342103162425"/>
          <joint name="joint3" class="large" range="-2.8973 2.8973"/>
          <geom name="link3_geom" size="0.11 0.12963892162464175" pos="0.0825 0 -0.1" quat="0.3381025890613105 -0 -0.9411092600065301 0"/>
          <body name="link4" pos="0.165 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
            <inertial pos="-0.10634 0.208838 0.054908" quat="0.6505803380648963 0.5298217208852506 -0.09620337157529757 0.5355175805695881" mass="28.70316" diaginertia="1.1187084935720666 0.9007448397452731 0.339842666682662"/>
            <joint name="joint4" class="large" range="-3.0718 -0.0698"/>
            <geom name="link4_geom" size="0.11 0.39276233271534583" pos="-0.0825 0.384 0" quat="0.7071067811865476 0.691331579834629 0.1485282691050961 -0"/>
            <body name="link5" pos="-0.165 0.768 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
              <inertial pos="-0.023906 0.08213 -0.076874" quat="0.987313261388638 -0.012195349714457498 0.07191866671900189 -0.1410372387308908" mass="9.807568" diaginertia="1.1764012245353739 0.9232989203411701 0.25709985512345584"/>
              <joint name="joint5" class="small" range="-2.8973 2.8973"/>
              <geom name="link5_geom" size="0.1 0.25" pos="0 0 -0.25" quat="6.123233995736766e-17 1 0 0"/>
              <body name="link6" quat="0.7071067811865476 0.7071067811865476 0 0">
                <inertial pos="0.120298 -0.028234 -0.021034" quat="0.10107538106878017 0.593319902124511 0.028722697791211893 0.7980791111890853" mass="13.33244" diaginertia="0.1869683592501682 0.13793195853431187 0.05113168221551995"/>
                <joint name="joint6" class="small" range="-0.0175 3.7525"/>
                <geom name="link6_geom" size="0.09 0.088" pos="0.088 0 0" quat="0.7071067811865476 0 -0.7071067811865475 0"/>
                <body name="link7" pos="0.176 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                  <inertial pos="0.021034 -0.008504 0.123194" quat="0.9929385219121223 -0.07620412059109807 0.07335951841924426 -0.05370665475716065" mass="5.884176" diaginertia="0.4075037719911839 0.3233752686193997 0.1445769593894182"/>
                  <joint name="joint7" class="small" range="-2.8973 2.8973"/>
                  <geom name="link7_geom" size="0.08 0.107" pos="0 0 0.107" quat="6.123233995736766e-17 1 0 0"/>
                  <site name="flange" size="0.02" pos="0 0 0.214"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="motor1" class="large" joint="joint1"/>
    <general name="motor2" class="large" joint="joint2"/>
    <general name="motor3" class="large" joint="joint3"/>
    <general name="motor4" class="large" joint="joint4"/>
    <general name="motor5" class="small" joint="joint5"/>
    <general name="motor6" class="small" joint="joint6"/>
    <general name="motor7" class="small" joint="joint7"/>
  </actuator>

  <custom>
    <numeric name="equiv_scale_time" size="1" data="3.48010216963685"/>
    <numeric name="equiv_scale_length" size="1" data="2"/>
    <numeric name="equiv_scale_mass" size="1" data="8"/>
  </custom>

  <keyframe>
    <key name="ready" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398"/>
  </keyframe>
</mujoco>
