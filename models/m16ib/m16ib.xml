<mujoco model="fanuc_m16ib20">
  <!-- FANUC M-16iB/20 flexible-joint plant. Every number: see models/README.md. The identified values
       are written by "testbed identify" (its write option) from models/prior.json. -->
  <compiler angle="radian" autolimits="true" />
  <custom>
    <!-- joint speed limits, link side, rad/s (165 165 175 350 340 520 deg/s) -->
    <numeric name="delta_payload" data="5.215824023e-09" />
    <numeric name="delta_links" data="5.526056516e-11" />
    <numeric name="delta_friction" data="6.663424435e-08" />
    <numeric name="max_speed" data="2.879793265791 2.879793265791 3.05432619099 6.10865238198 5.934119456781 9.075712110371" />
  <numeric name="payload_yaw" data="-1.105201025" /><numeric name="stiffness_lo" data="536994.3774 4595021.142 4886248.297 110450.7034 413963.496 82844.36801" /><numeric name="stiffness_hi" data="558600.4524 5000000 5000000 199921.8024 533201.0394 91284.95338" /><numeric name="damping_ratio" data="0.026172" /><numeric name="damping_ratio_lo" data="0.01983" /><numeric name="damping_ratio_hi" data="0.03623" /><numeric name="payload_base" data="0.05564117841362178 -2.139201746577712e-11 0.12718127379999997 0.6123703763574804 0.3535569576572475 0.3535569575666457 0.6123703761680233 0.0 0.0 0.09999999999999999 1.0 0.0 0.0 -1.0625716972967325e-10 0.12282245220738826 -2.864808315172887e-11 0.15999999999999998 1.0 0.0 0.0 -1.0625716972967325e-10" /><numeric name="delta_payload_lo" data="0" /><numeric name="delta_payload_hi" data="0.0001" /><numeric name="delta_links_lo" data="0" /><numeric name="delta_links_hi" data="1.1648697e-05" /><numeric name="delta_friction_lo" data="0" /><numeric name="delta_friction_hi" data="0.001102149872" /></custom>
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
      <joint name="theta1" type="hinge" axis="0 0 1" armature="0.0002819275924" damping="0.0009678188699" frictionloss="0.008756886339" />
    </body>
    <body name="link1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0.03432082207 -1.369718835e-07 0.45" mass="79.59690681" diaginertia="1.928809925 2.045978231 1.374788156" />
      <joint name="q1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" damping="29.0345661" frictionloss="0.8756886339" />
      <geom name="link1_geom" type="capsule" fromto="0 0 0.3 0 0 0.65" size="0.16" />
      <body name="rotor2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
        <joint name="theta2" type="hinge" axis="0 0 1" armature="0.0006909792435" damping="0.0009740817379" frictionloss="0.01010024408" />
      </body>
      <body name="link2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0.2549586364 0.01185015743 0.04217408082" mass="47.72999076" diaginertia="0.4026558847 2.91856305 2.916331314" />
        <joint name="q2" type="hinge" axis="0 0 1" range="-1.5707963267948966 2.792526803190927" damping="29.22245214" frictionloss="1.010024408" />
        <geom name="link2_geom" type="capsule" fromto="0 0 0 0.77 0 0" size="0.09" />
        <body name="rotor3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
          <joint name="theta3" type="hinge" axis="0 0 1" armature="0.0004085449856" damping="0.0005952262175" frictionloss="0.005992689943" />
        </body>
        <body name="link3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0.2287758677 0.08825415503 -0.01210412849" mass="40.49300077" diaginertia="0.5579407333 0.4950902479 0.6143652755" />
          <joint name="q3" type="hinge" axis="0 0 1" range="-2.9670597283903604 5.061454830783556" damping="14.88065544" frictionloss="0.4993908286" />
          <geom name="link3_geom" type="capsule" fromto="0 0.12 0 0.1 -0.1 0" size="0.1" />
          <body name="rotor4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
            <joint name="theta4" type="hinge" axis="0 0 1" armature="0.001" damping="0.002010911208" frictionloss="0.03377441495" />
          </body>
          <body name="link4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0.06 -0.01187510108 0.3234691956" mass="25.41953387" diaginertia="0.8426664471 0.8426664471 0.288" />
            <joint name="q4" type="hinge" axis="0 0 1" range="-3.490658503988659 3.490658503988659" damping="1.005455604" frictionloss="0.4221801869" />
            <geom name="link4_geom" type="capsule" fromto="0 0 0.1 0 0 0.74" size="0.06" />
            <body name="rotor5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
              <joint name="theta5" type="hinge" axis="0 0 1" armature="0.0001" damping="0.0001991324783" frictionloss="0.00375920314" />
            </body>
            <body name="link5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0.05571456345 -0.004487511392 0.08001696174" mass="8.106670093" diaginertia="0.2293398062 0.2139496515 0.04008945772" />
              <joint name="q5" type="hinge" axis="0 0 1" range="-2.443460952792061 2.443460952792061" damping="0.9956623913" frictionloss="0.1253067713" />
              <geom name="link5_geom" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06" />
              <body name="rotor6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
                <joint name="theta6" type="hinge" axis="0 0 1" armature="0.0001" damping="0.0001970510148" frictionloss="0.005651611458" />
              </body>
              <body name="link6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0.05 0.04183752194 0.01" mass="4" diaginertia="0.003166959122 0.00310967942 0.004238401342" />
                <joint name="q6" type="hinge" axis="0 0 1" range="-7.853981633974483 7.853981633974483" damping="0.492627537" frictionloss="0.0941935243" />
                <geom name="link6_geom" type="capsule" fromto="0 0 0.06 0 0 0.1" size="0.05" />
                <site name="flange" pos="0 0 0.1" quat="1.0 0 0 0" />
                <body name="payload" pos="0 0 0.1" quat="1.0 0 0 0">
                  <inertial pos="0.02498037498 -0.04971842316 0.1271812738" mass="18.37" quat="0.8426613475 0.4865173004 0.115351467 0.1997919139" diaginertia="0.1473740197 0.1222192403 0.04474944606" />
                  <geom name="payload_leg_a" type="box" pos="0 0 0.1" size="0.04 0.04 0.1" rgba="0.6 0.6 0.65 1" quat="0.8511623862 0 0 -0.5249024597" />
                  <geom name="payload_leg_b" type="box" pos="0.05514173137 -0.10974855 0.16" size="0.082822452229299 0.04 0.04" rgba="0.6 0.6 0.65 1" quat="0.8511623862 0 0 -0.5249024597" />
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
    <fixed name="spring1" stiffness="547690.8819" damping="234.7370233" springlength="0">
      <joint joint="q1" coef="1" />
      <joint joint="theta1" coef="-0.005728231597845602" />
    </fixed>
    <fixed name="spring2" stiffness="4999998.012" damping="1216.15274" springlength="0">
      <joint joint="q2" coef="1" />
      <joint joint="theta2" coef="-0.00570486673744203" />
    </fixed>
    <fixed name="spring3" stiffness="4999982.66" damping="598.0627632" springlength="0">
      <joint joint="q3" coef="1" />
      <joint joint="theta3" coef="-0.005220981058766391" />
    </fixed>
    <fixed name="spring4" stiffness="153757.8135" damping="27.53099899" springlength="0">
      <joint joint="q4" coef="1" />
      <joint joint="theta4" coef="-0.044238683127572016" />
    </fixed>
    <fixed name="spring5" stiffness="422078.6675" damping="35.97939166" springlength="0">
      <joint joint="q5" coef="1" />
      <joint joint="theta5" coef="-0.01456221198156682" />
    </fixed>
    <fixed name="spring6" stiffness="87108.8237" damping="6.571964037" springlength="0">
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
