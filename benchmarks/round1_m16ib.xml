<mujoco model="fanuc_m16ib20">
  <!-- The round-1 estimate of models/m16ib.xml (before identification): the starting point and prior
       of benchmarks/identify.py run with its model option pointing here, which reproduces the
       shipped model. -->
  <compiler angle="radian" autolimits="true"/>
  <custom>
    <!-- joint speed limits, link side, rad/s (165 165 175 350 340 520 deg/s) -->
    <numeric name="mismatch_mass_rel" data="0.05"/>
    <numeric name="mismatch_friction_rel" data="0.2"/>
    <numeric name="mismatch_stiffness_rel" data="0.1"/>
    <numeric name="max_speed" data="2.879793265791 2.879793265791 3.05432619099 6.10865238198 5.934119456781 9.075712110371"/>
  </custom>
  <option timestep="0.0005" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.95 0.8 0.1 1"/>
    <site size="0.01"/>
  </default>
  <worldbody>
    <geom name="base" type="cylinder" size="0.22 0.15" pos="0 0 0.15" rgba="0.3 0.3 0.3 1"/>
    <body name="rotor1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
      <joint name="theta1" type="hinge" axis="0 0 1" armature="0.001" damping="0.001" frictionloss="0.045"/>
    </body>
    <body name="link1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0.05 0 0.45" mass="80.0" diaginertia="2.2 2.4 2.0"/>
      <joint name="q1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" damping="30" frictionloss="4.5"/>
      <geom name="link1_geom" type="capsule" fromto="0 0 0.3 0 0 0.65" size="0.16"/>
      <body name="rotor2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
        <joint name="theta2" type="hinge" axis="0 0 1" armature="0.001" damping="0.001" frictionloss="0.045"/>
      </body>
      <body name="link2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0.35 0 0.05" mass="52.0" diaginertia="0.45 3.6 3.6"/>
        <joint name="q2" type="hinge" axis="0 0 1" range="-1.5707963267948966 2.792526803190927" damping="30" frictionloss="4.5"/>
        <geom name="link2_geom" type="capsule" fromto="0 0 0 0.77 0 0" size="0.09"/>
        <body name="rotor3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
          <joint name="theta3" type="hinge" axis="0 0 1" armature="0.0008" damping="0.0008" frictionloss="0.036"/>
        </body>
        <body name="link3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0.1 0.03 0" mass="36.0" diaginertia="0.65 0.5 0.65"/>
          <joint name="q3" type="hinge" axis="0 0 1" range="-2.9670597283903604 5.061454830783556" damping="20" frictionloss="3.0"/>
          <geom name="link3_geom" type="capsule" fromto="0 0.12 0 0.1 -0.1 0" size="0.1"/>
          <body name="rotor4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
            <joint name="theta4" type="hinge" axis="0 0 1" armature="0.00025" damping="0.002" frictionloss="0.024"/>
          </body>
          <body name="link4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0.35" mass="20.0" diaginertia="0.95 0.95 0.07"/>
            <joint name="q4" type="hinge" axis="0 0 1" range="-3.490658503988659 3.490658503988659" damping="1.0" frictionloss="0.3"/>
            <geom name="link4_geom" type="capsule" fromto="0 0 0.1 0 0 0.74" size="0.06"/>
            <body name="rotor5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
              <joint name="theta5" type="hinge" axis="0 0 1" armature="0.00015" damping="0.0002" frictionloss="0.009"/>
            </body>
            <body name="link5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 -0.03 0" mass="7.0" diaginertia="0.035 0.025 0.035"/>
              <joint name="q5" type="hinge" axis="0 0 1" range="-2.443460952792061 2.443460952792061" damping="1.0" frictionloss="0.3"/>
              <geom name="link5_geom" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
              <body name="rotor6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
                <joint name="theta6" type="hinge" axis="0 0 1" armature="0.00012" damping="0.0002" frictionloss="0.009"/>
              </body>
              <body name="link6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0.085" mass="2.0" diaginertia="0.003 0.003 0.004"/>
                <joint name="q6" type="hinge" axis="0 0 1" range="-7.853981633974483 7.853981633974483" damping="0.5" frictionloss="0.15"/>
                <geom name="link6_geom" type="capsule" fromto="0 0 0.06 0 0 0.1" size="0.05"/>
                <site name="flange" pos="0 0 0.1" quat="1.0 0 0 0"/>
                <body name="payload" pos="0 0 0.1" quat="1.0 0 0 0">
                  <inertial pos="0.055641178413295 0 0.127181273816004" mass="18.37" fullinertia="0.064116113024859 0.147374019666019 0.102852573307826 0 -0.033544953641807 0"/>
                  <geom name="payload_leg_a" type="box" pos="0 0 0.1" size="0.04 0.04 0.1" rgba="0.6 0.6 0.65 1"/>
                  <geom name="payload_leg_b" type="box" pos="0.122822452229299 0 0.16" size="0.082822452229299 0.04 0.04" rgba="0.6 0.6 0.65 1"/>
                  <site name="tcp" pos="0.205644904458599 0 0.16"/>
                  <site name="imu" pos="0.175644904458599 0 0.2"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="spring1" stiffness="2000000.0" damping="2000" springlength="0">
      <joint joint="q1" coef="1"/>
      <joint joint="theta1" coef="-0.005728231597845602"/>
    </fixed>
    <fixed name="spring2" stiffness="2000000.0" damping="2000" springlength="0">
      <joint joint="q2" coef="1"/>
      <joint joint="theta2" coef="-0.00570486673744203"/>
    </fixed>
    <fixed name="spring3" stiffness="1000000.0" damping="1000" springlength="0">
      <joint joint="q3" coef="1"/>
      <joint joint="theta3" coef="-0.005220981058766391"/>
    </fixed>
    <fixed name="spring4" stiffness="200000.0" damping="60" springlength="0">
      <joint joint="q4" coef="1"/>
      <joint joint="theta4" coef="-0.044238683127572016"/>
    </fixed>
    <fixed name="spring5" stiffness="200000.0" damping="60" springlength="0">
      <joint joint="q5" coef="1"/>
      <joint joint="theta5" coef="-0.01456221198156682"/>
    </fixed>
    <fixed name="spring6" stiffness="100000.0" damping="30" springlength="0">
      <joint joint="q6" coef="1"/>
      <joint joint="theta6" coef="-0.01997471554993679"/>
    </fixed>
  </tendon>
  <actuator>
    <motor name="u1" joint="theta1" gear="1" ctrlrange="-10.21 10.21"/>
    <motor name="u2" joint="theta2" gear="1" ctrlrange="-10.21 10.21"/>
    <motor name="u3" joint="theta3" gear="1" ctrlrange="-8.6 8.6"/>
    <motor name="u4" joint="theta4" gear="1" ctrlrange="-4.3 4.3"/>
    <motor name="u5" joint="theta5" gear="1" ctrlrange="-1.58 1.58"/>
    <motor name="u6" joint="theta6" gear="1" ctrlrange="-1.58 1.58"/>
  </actuator>
  <sensor>
    <jointpos name="enc_pos1" joint="theta1"/>
    <jointvel name="enc_vel1" joint="theta1"/>
    <jointpos name="enc_pos2" joint="theta2"/>
    <jointvel name="enc_vel2" joint="theta2"/>
    <jointpos name="enc_pos3" joint="theta3"/>
    <jointvel name="enc_vel3" joint="theta3"/>
    <jointpos name="enc_pos4" joint="theta4"/>
    <jointvel name="enc_vel4" joint="theta4"/>
    <jointpos name="enc_pos5" joint="theta5"/>
    <jointvel name="enc_vel5" joint="theta5"/>
    <jointpos name="enc_pos6" joint="theta6"/>
    <jointvel name="enc_vel6" joint="theta6"/>
    <accelerometer name="imu_acc" site="imu"/>
    <framepos name="tcp_pos" objtype="site" objname="tcp"/>
    <framequat name="tcp_quat" objtype="site" objname="tcp"/>
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0 0 0 0 0 0 -107.86797560585208 -1.570796326794897 0 0"/>
  </keyframe>
</mujoco>
