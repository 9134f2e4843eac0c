<mujoco model="fanuc_m16ib20">
  <!-- FANUC M-16iB/20 flexible-joint plant. Every number: see models/README.md. -->
  <compiler angle="radian" autolimits="true" />
  <custom>
    <!-- joint speed limits, link side, rad/s (165 165 175 350 340 520 deg/s) -->
    <!-- model mismatch of the default plant: uniform relative half-widths (identification accuracy) -->
    <numeric name="mismatch_mass_rel" data="0.0002690250112" />
    <numeric name="mismatch_friction_rel" data="0.0008604502474" />
    <numeric name="mismatch_stiffness_rel" data="0.1181236075" />
    <numeric name="max_speed" data="2.879793265791 2.879793265791 3.05432619099 6.10865238198 5.934119456781 9.075712110371" />
  </custom>
  <option timestep="0.0005" integrator="RK4" gravity="0 0 -9.81">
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
      <joint name="theta1" type="hinge" axis="0 0 1" armature="0.0005431327276" damping="0.001190023071" frictionloss="0.01361106842" />
    </body>
    <body name="link1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0.03119312247 -0.0001009902132 0.45" mass="79.77097497" diaginertia="2.171521802 2.357892543 1.929414339" />
      <joint name="q1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" damping="35.70069212" frictionloss="1.361106842" />
      <geom name="link1_geom" type="capsule" fromto="0 0 0.3 0 0 0.65" size="0.16" />
      <body name="rotor2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
        <joint name="theta2" type="hinge" axis="0 0 1" armature="0.0007274833342" damping="0.001062711497" frictionloss="0.009832404949" />
      </body>
      <body name="link2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0.3347280341 0.01439371833 0.04146765652" mass="46.18555032" diaginertia="0.4456107423 3.446701789 3.446001505" />
        <joint name="q2" type="hinge" axis="0 0 1" range="-1.5707963267948966 2.792526803190927" damping="31.88134491" frictionloss="0.9832404949" />
        <geom name="link2_geom" type="capsule" fromto="0 0 0 0.77 0 0" size="0.09" />
        <body name="rotor3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
          <joint name="theta3" type="hinge" axis="0 0 1" armature="0.000458394442" damping="0.0007808355385" frictionloss="0.004255344799" />
        </body>
        <body name="link3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0.1168803196 0.03962776889 -0.011445743" mass="29.03114004" diaginertia="0.6422276976 0.497839983 0.6446158314" />
          <joint name="q3" type="hinge" axis="0 0 1" range="-2.9670597283903604 5.061454830783556" damping="19.52088846" frictionloss="0.3546120666" />
          <geom name="link3_geom" type="capsule" fromto="0 0.12 0 0.1 -0.1 0" size="0.1" />
          <body name="rotor4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
            <joint name="theta4" type="hinge" axis="0 0 1" armature="0.01" damping="0.002211236182" frictionloss="0.03142326583" />
          </body>
          <body name="link4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0.06 -0.01486284379 0.3600046791" mass="18.33528989" diaginertia="0.9229985692 0.9230553819 0.07212691298" />
            <joint name="q4" type="hinge" axis="0 0 1" range="-3.490658503988659 3.490658503988659" damping="1.105618091" frictionloss="0.3927908229" />
            <geom name="link4_geom" type="capsule" fromto="0 0 0.1 0 0 0.74" size="0.06" />
            <body name="rotor5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
              <joint name="theta5" type="hinge" axis="0 0 1" armature="0.0001000000001" damping="0.0002116617275" frictionloss="0.0008508941298" />
            </body>
            <body name="link5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0.05999999998 0.02399430022 0.02574095381" mass="12.19445221" diaginertia="0.03402839132 0.02461256421 0.03338448248" />
              <joint name="q5" type="hinge" axis="0 0 1" range="-2.443460952792061 2.443460952792061" damping="1.058308637" frictionloss="0.02836313766" />
              <geom name="link5_geom" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06" />
              <body name="rotor6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
                <joint name="theta6" type="hinge" axis="0 0 1" armature="0.0001000000002" damping="0.0002113559727" frictionloss="0.003694496406" />
              </body>
              <body name="link6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0.04999998271 0.04431983179 0.03000000063" mass="9.998607779" diaginertia="0.002952156779 0.002937732681 0.003894554836" />
                <joint name="q6" type="hinge" axis="0 0 1" range="-7.853981633974483 7.853981633974483" damping="0.5283899319" frictionloss="0.06157494009" />
                <geom name="link6_geom" type="capsule" fromto="0 0 0.06 0 0 0.1" size="0.05" />
                <site name="flange" pos="0 0 0.1" quat="1.0 0 0 0" />
                <body name="payload" pos="0 0 0.1" quat="1.0 0 0 0">
                  <inertial pos="0.01918727999 -0.0522282397 0.1271812738" mass="18.37" quat="0.8526389767 0.4922779648 0.08756397607 0.1516632153" diaginertia="0.1473740197 0.1222192403 0.04474944606" />
                  <geom name="payload_leg_a" type="box" pos="0 0 0.1" size="0.04 0.04 0.1" rgba="0.6 0.6 0.65 1" quat="0.8200120637 0 0 -0.5723462373" />
                  <geom name="payload_leg_b" type="box" pos="0.04235404152 -0.1152887242 0.16" size="0.082822452229299 0.04 0.04" rgba="0.6 0.6 0.65 1" quat="0.8200120637 0 0 -0.5723462373" />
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
    <fixed name="spring1" stiffness="1116129.955" damping="12196.147" springlength="0">
      <joint joint="q1" coef="1" />
      <joint joint="theta1" coef="-0.005728231597845602" />
    </fixed>
    <fixed name="spring2" stiffness="18760137.54" damping="3102.024533" springlength="0">
      <joint joint="q2" coef="1" />
      <joint joint="theta2" coef="-0.00570486673744203" />
    </fixed>
    <fixed name="spring3" stiffness="1108153.688" damping="12618.63246" springlength="0">
      <joint joint="q3" coef="1" />
      <joint joint="theta3" coef="-0.005220981058766391" />
    </fixed>
    <fixed name="spring4" stiffness="10040.10693" damping="360.3328235" springlength="0">
      <joint joint="q4" coef="1" />
      <joint joint="theta4" coef="-0.044238683127572016" />
    </fixed>
    <fixed name="spring5" stiffness="2050637.865" damping="97.7058349" springlength="0">
      <joint joint="q5" coef="1" />
      <joint joint="theta5" coef="-0.01456221198156682" />
    </fixed>
    <fixed name="spring6" stiffness="60842.38978" damping="78.84880518" springlength="0">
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
