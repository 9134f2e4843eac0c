<mujoco model="fanuc_m16ib20">
  <!-- FANUC M-16iB/20 flexible-joint plant. Every number: see models/m16ib/README.md. The values here are
       the prior's (models/m16ib/prior.json); the identified ones are in m16ib.identified.json beside this file,
       written by "testbed identify" (its write option) and applied when the robot loads (testbed/model/overlay.py). -->
  <compiler angle="radian" autolimits="true" />
  <custom>
    <!-- joint speed limits, link side, rad/s (165 165 175 350 340 520 deg/s) -->
    <numeric name="max_speed" data="2.879793265791 2.879793265791 3.05432619099 6.10865238198 5.934119456781 9.075712110371" />
    <!-- the payload's mass frame and geometry in the prior's orientation (testbed/identify/params.py) -->
    <numeric name="payload_base" data="0.05564117841362178 -2.139201746577712e-11 0.12718127379999997 0.6123703763574804 0.3535569576572475 0.3535569575666457 0.6123703761680233 0.0 0.0 0.09999999999999999 1.0 0.0 0.0 -1.0625716972967325e-10 0.12282245220738826 -2.864808315172887e-11 0.15999999999999998 1.0 0.0 0.0 -1.0625716972967325e-10" />
  </custom>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable" />
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.95 0.8 0.1 1" />
    <site size="0.01" />
  </default>
  <worldbody>
    <geom name="base" type="cylinder" size="0.22 0.15" pos="0 0 0.15" rgba="0.3 0.3 0.3 1" />
    <body name="rotor1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
      <joint name="theta1" type="hinge" axis="0 0 1" armature="0.001" damping="0.001" frictionloss="0.045" />
    </body>
    <body name="link1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0.05 0 0.45" mass="80" diaginertia="2.2 2.4 2" />
      <joint name="q1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" damping="30" frictionloss="4.5" />
      <geom name="link1_geom" type="capsule" fromto="0 0 0.3 0 0 0.65" size="0.16" />
      <body name="rotor2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
        <joint name="theta2" type="hinge" axis="0 0 1" armature="0.001" damping="0.001" frictionloss="0.045" />
      </body>
      <body name="link2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0.35 0 0.05" mass="52" diaginertia="0.45 3.6 3.6" />
        <joint name="q2" type="hinge" axis="0 0 1" range="-1.5707963267948966 2.792526803190927" damping="30" frictionloss="4.5" />
        <geom name="link2_geom" type="capsule" fromto="0 0 0 0.77 0 0" size="0.09" />
        <body name="rotor3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
          <joint name="theta3" type="hinge" axis="0 0 1" armature="0.0008" damping="0.0008" frictionloss="0.036" />
        </body>
        <body name="link3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0.1 0.03 0" mass="36" diaginertia="0.65 0.5 0.65" />
          <joint name="q3" type="hinge" axis="0 0 1" range="-2.9670597283903604 5.061454830783556" damping="20" frictionloss="3" />
          <geom name="link3_geom" type="capsule" fromto="0 0.12 0 0.1 -0.1 0" size="0.1" />
          <body name="rotor4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
            <joint name="theta4" type="hinge" axis="0 0 1" armature="0.00025" damping="0.002" frictionloss="0.024" />
          </body>
          <body name="link4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0.35" mass="20" diaginertia="0.95 0.95 0.07" />
            <joint name="q4" type="hinge" axis="0 0 1" range="-3.490658503988659 3.490658503988659" damping="1" frictionloss="0.3" />
            <geom name="link4_geom" type="capsule" fromto="0 0 0.1 0 0 0.74" size="0.06" />
            <body name="rotor5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
              <joint name="theta5" type="hinge" axis="0 0 1" armature="0.00015" damping="0.0002" frictionloss="0.009" />
            </body>
            <body name="link5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 -0.03 0" mass="7" diaginertia="0.035 0.025 0.035" />
              <joint name="q5" type="hinge" axis="0 0 1" range="-2.443460952792061 2.443460952792061" damping="1" frictionloss="0.3" />
              <geom name="link5_geom" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06" />
              <body name="rotor6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
                <joint name="theta6" type="hinge" axis="0 0 1" armature="0.00012" damping="0.0002" frictionloss="0.009" />
              </body>
              <body name="link6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0.085" mass="2" diaginertia="0.003 0.003 0.004" />
                <joint name="q6" type="hinge" axis="0 0 1" range="-7.853981633974483 7.853981633974483" damping="0.5" frictionloss="0.15" />
                <geom name="link6_geom" type="capsule" fromto="0 0 0.06 0 0 0.1" size="0.05" />
                <site name="flange" pos="0 0 0.1" quat="1.0 0 0 0" />
                <body name="payload" pos="0 0 0.1" quat="1.0 0 0 0">
                  <inertial pos="0.05564117841 -2.139201747e-11 0.1271812738" mass="18.37" quat="0.6123703764 0.3535569577 0.3535569576 0.6123703762" diaginertia="0.1473740197 0.1222192403 0.04474944606" />
                  <geom name="payload_leg_a" type="box" pos="0 0 0.1" size="0.04 0.04 0.1" rgba="0.6 0.6 0.65 1" quat="1 0 0 -1.062571697e-10" />
                  <geom name="payload_leg_b" type="box" pos="0.1228224522 -2.864808315e-11 0.16" size="0.082822452229299 0.04 0.04" rgba="0.6 0.6 0.65 1" quat="1 0 0 -1.062571697e-10" />
                  <site name="tcp" pos="0.205644904458599 0 0.16" />
                  <site name="imu" pos="0.175644904458599 0 0.2" />
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="spring1" stiffness="2000000" damping="436.4139408" springlength="0">
      <joint joint="q1" coef="1" />
      <joint joint="theta1" coef="-0.005728231597845602" />
    </fixed>
    <fixed name="spring2" stiffness="2000000" damping="690.2426657" springlength="0">
      <joint joint="q2" coef="1" />
      <joint joint="theta2" coef="-0.00570486673744203" />
    </fixed>
    <fixed name="spring3" stiffness="1000000" damping="243.9314346" springlength="0">
      <joint joint="q3" coef="1" />
      <joint joint="theta3" coef="-0.005220981058766391" />
    </fixed>
    <fixed name="spring4" stiffness="200000" damping="25.00450764" springlength="0">
      <joint joint="q4" coef="1" />
      <joint joint="theta4" coef="-0.044238683127572016" />
    </fixed>
    <fixed name="spring5" stiffness="200000" damping="25.76150899" springlength="0">
      <joint joint="q5" coef="1" />
      <joint joint="theta5" coef="-0.01456221198156682" />
    </fixed>
    <fixed name="spring6" stiffness="100000" damping="6.697680292" springlength="0">
      <joint joint="q6" coef="1" />
      <joint joint="theta6" coef="-0.01997471554993679" />
    </fixed>
  </tendon>
  <actuator>
    <motor name="u1" joint="theta1" gear="1" ctrlrange="-10.21 10.21" />
    <motor name="u2" joint="theta2" gear="1" ctrlrange="-10.21 10.21" />
    <motor name="u3" joint="theta3" gear="1" ctrlrange="-8.6 8.6" />
    <motor name="u4" joint="theta4" gear="1" ctrlrange="-4.3 4.3" />
    <motor name="u5" joint="theta5" gear="1" ctrlrange="-1.58 1.58" />
    <motor name="u6" joint="theta6" gear="1" ctrlrange="-1.58 1.58" />
  </actuator>
  <sensor>
    <jointpos name="enc_pos1" joint="theta1" />
    <jointvel name="enc_vel1" joint="theta1" />
    <jointpos name="enc_pos2" joint="theta2" />
    <jointvel name="enc_vel2" joint="theta2" />
    <jointpos name="enc_pos3" joint="theta3" />
    <jointvel name="enc_vel3" joint="theta3" />
    <jointpos name="enc_pos4" joint="theta4" />
    <jointvel name="enc_vel4" joint="theta4" />
    <jointpos name="enc_pos5" joint="theta5" />
    <jointvel name="enc_vel5" joint="theta5" />
    <jointpos name="enc_pos6" joint="theta6" />
    <jointvel name="enc_vel6" joint="theta6" />
    <accelerometer name="imu_acc" site="imu" />
    <framepos name="tcp_pos" objtype="site" objname="tcp" />
    <framequat name="tcp_quat" objtype="site" objname="tcp" />
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0 0 0 0 0 0 -107.86797560585208 -1.570796326794897 0 0" />
  </keyframe>
</mujoco>
