<mujoco model="fanuc_m16ib20">
  <!-- FANUC M-16iB/20 flexible-joint plant. Every number: see models/README.md. -->
  <compiler angle="radian" autolimits="true" />
  <custom>
    <!-- joint speed limits, link side, rad/s (165 165 175 350 340 520 deg/s) -->
    <!-- model mismatch of the default plant: uniform relative half-widths (identification accuracy) -->
    <numeric name="mismatch_mass_rel" data="0.0001472633601" />
    <numeric name="mismatch_friction_rel" data="0.001836329763" />
    <numeric name="mismatch_stiffness_rel" data="0.3217974183" />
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
      <joint name="theta1" type="hinge" axis="0 0 1" armature="0.0005431193633" damping="0.001189109852" frictionloss="0.01361223588" />
    </body>
    <body name="link1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0.03119236272 -1.213462498e-05 0.45" mass="79.77091223" diaginertia="2.171523391 2.357894382 1.929417773" />
      <joint name="q1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" damping="35.67329556" frictionloss="1.361223588" />
      <geom name="link1_geom" type="capsule" fromto="0 0 0.3 0 0 0.65" size="0.16" />
      <body name="rotor2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
        <joint name="theta2" type="hinge" axis="0 0 1" armature="0.0007274486332" damping="0.001062726229" frictionloss="0.009833405477" />
      </body>
      <body name="link2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0.3347352871 0.01439753118 0.04159328403" mass="46.18868128" diaginertia="0.4456108471 3.446652899 3.445952344" />
        <joint name="q2" type="hinge" axis="0 0 1" range="-1.5707963267948966 2.792526803190927" damping="31.88178688" frictionloss="0.9833405477" />
        <geom name="link2_geom" type="capsule" fromto="0 0 0 0.77 0 0" size="0.09" />
        <body name="rotor3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
          <joint name="theta3" type="hinge" axis="0 0 1" armature="0.0004583470138" damping="0.0007808531149" frictionloss="0.004255586646" />
        </body>
        <body name="link3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0.1168465971 0.03962450753 -0.0112683177" mass="29.02489977" diaginertia="0.6422257015 0.4978390629 0.6446124609" />
          <joint name="q3" type="hinge" axis="0 0 1" range="-2.9670597283903604 5.061454830783556" damping="19.52132787" frictionloss="0.3546322205" />
          <geom name="link3_geom" type="capsule" fromto="0 0.12 0 0.1 -0.1 0" size="0.1" />
          <body name="rotor4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
            <joint name="theta4" type="hinge" axis="0 0 1" armature="0.01" damping="0.002211550501" frictionloss="0.03142592081" />
          </body>
          <body name="link4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0.06 -0.01577025808 0.3600065292" mass="18.36021218" diaginertia="0.9229879159 0.9230447097 0.07212857195" />
            <joint name="q4" type="hinge" axis="0 0 1" range="-3.490658503988659 3.490658503988659" damping="1.10577525" frictionloss="0.3928240101" />
            <geom name="link4_geom" type="capsule" fromto="0 0 0.1 0 0 0.74" size="0.06" />
            <body name="rotor5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
              <joint name="theta5" type="hinge" axis="0 0 1" armature="0.0001000000004" damping="0.0002116570288" frictionloss="0.0008509027059" />
            </body>
            <body name="link5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0.05999999995 0.02400101935 0.02591473407" mass="12.19118573" diaginertia="0.03402800628 0.02461242403 0.03338380171" />
              <joint name="q5" type="hinge" axis="0 0 1" range="-2.443460952792061 2.443460952792061" damping="1.058285144" frictionloss="0.02836342353" />
              <geom name="link5_geom" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06" />
              <body name="rotor6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
                <joint name="theta6" type="hinge" axis="0 0 1" armature="0.0001000000002" damping="0.0002115794503" frictionloss="0.003694744111" />
              </body>
              <body name="link6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0.04999997938 0.04431014031 0.03000000121" mass="9.998308672" diaginertia="0.002952152661 0.00293772325 0.003894543069" />
                <joint name="q6" type="hinge" axis="0 0 1" range="-7.853981633974483 7.853981633974483" damping="0.5289486257" frictionloss="0.06157906852" />
                <geom name="link6_geom" type="capsule" fromto="0 0 0.06 0 0 0.1" size="0.05" />
                <site name="flange" pos="0 0 0.1" quat="1.0 0 0 0" />
                <body name="payload" pos="0 0 0.1" quat="1.0 0 0 0">
                  <inertial pos="0.01919348535 -0.05222595959 0.1271812738" mass="18.37" quat="0.8526299653 0.492272762 0.08759322089 0.1517138681" diaginertia="0.1473740197 0.1222192403 0.04474944606" />
                  <geom name="payload_leg_a" type="box" pos="0 0 0.1" size="0.04 0.04 0.1" rgba="0.6 0.6 0.65 1" quat="0.8200460639 0 0 -0.5722975215" />
                  <geom name="payload_leg_b" type="box" pos="0.04236773923 -0.1152836911 0.16" size="0.082822452229299 0.04 0.04" rgba="0.6 0.6 0.65 1" quat="0.8200460639 0 0 -0.5722975215" />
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
    <fixed name="spring1" stiffness="1247694.853" damping="8239.579424" springlength="0">
      <joint joint="q1" coef="1" />
      <joint joint="theta1" coef="-0.005728231597845602" />
    </fixed>
    <fixed name="spring2" stiffness="25643468.6" damping="4868.288077" springlength="0">
      <joint joint="q2" coef="1" />
      <joint joint="theta2" coef="-0.00570486673744203" />
    </fixed>
    <fixed name="spring3" stiffness="959305.6368" damping="19925.70414" springlength="0">
      <joint joint="q3" coef="1" />
      <joint joint="theta3" coef="-0.005220981058766391" />
    </fixed>
    <fixed name="spring4" stiffness="10097.62096" damping="69.17389472" springlength="0">
      <joint joint="q4" coef="1" />
      <joint joint="theta4" coef="-0.044238683127572016" />
    </fixed>
    <fixed name="spring5" stiffness="2454397.757" damping="21.09473985" springlength="0">
      <joint joint="q5" coef="1" />
      <joint joint="theta5" coef="-0.01456221198156682" />
    </fixed>
    <fixed name="spring6" stiffness="71546.33852" damping="12.64149243" springlength="0">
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
