<mujoco model="fanuc_m16ib20">
  <!-- FANUC M-16iB/20 flexible-joint plant. Every number: see models/m16ib/README.md. The identified values
       are written by "testbed identify" (its write option) from models/m16ib/prior.json. -->
  <compiler angle="radian" autolimits="true" />
  <custom>
    <!-- joint speed limits, link side, rad/s (165 165 175 350 340 520 deg/s) -->
    <numeric name="delta_payload" data="0.03497354513" />
    <numeric name="delta_links" data="-0.1428693254 -0.1237480769 -0.04442465269 -0.2763263336 -0.2598012667 -0.3447092269" />
    <numeric name="delta_friction" data="1.387812466 -0.04533078049 0.4185636338 0.04820592724 0.5185091705 0.6494021189" />
    <numeric name="max_speed" data="2.879793265791 2.879793265791 3.05432619099 6.10865238198 5.934119456781 9.075712110371" />
  <numeric name="payload_yaw" data="-1.081133766" /><numeric name="stiffness_lo" data="91135.43061 681397.2401 54870.81818 20814.20447 18055.55823 8454.60863" /><numeric name="stiffness_hi" data="5000000 5000000 1599341.466 1013479.712 1075773.994 145431.0923" /><numeric name="damping_ratio" data="0.026172" /><numeric name="damping_ratio_lo" data="0.01983" /><numeric name="damping_ratio_hi" data="0.03623" /><numeric name="payload_base" data="0.05564117841362178 -2.139201746577712e-11 0.12718127379999997 0.6123703763574804 0.3535569576572475 0.3535569575666457 0.6123703761680233 0.0 0.0 0.09999999999999999 1.0 0.0 0.0 -1.0625716972967325e-10 0.12282245220738826 -2.864808315172887e-11 0.15999999999999998 1.0 0.0 0.0 -1.0625716972967325e-10" /><numeric name="delta_payload_lo" data="-0.07425734345" /><numeric name="delta_payload_hi" data="0.08626299804" /><numeric name="delta_links_lo" data="-0.45 -0.4414860493 -0.240336142 -0.4438330993 -0.45 -0.45" /><numeric name="delta_links_hi" data="0.5815910731 0.1939898955 0.07593373359 0.2176900284 0.6546427352 0.1569344088" /><numeric name="delta_friction_lo" data="-0.4499999997 -0.45 -0.4348458464 -0.45 -0.4265531203 -0.4497831266" /><numeric name="delta_friction_hi" data="1.4 0.7311608678 0.5209085066 0.7165850281 0.6427152807 0.7592949743" /></custom>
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
      <joint name="theta1" type="hinge" axis="0 0 1" armature="0.0007704359031" damping="0.0009739728698" frictionloss="0.009966364747" />
    </body>
    <body name="link1" pos="0 0 0" quat="1.0 0 0 0">
      <inertial pos="0.03466429351 -1.638498515e-07 0.45" mass="79.60196498" diaginertia="1.93410672 2.052640856 1.386747576" />
      <joint name="q1" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604" damping="29.21918609" frictionloss="0.9966364747" />
      <geom name="link1_geom" type="capsule" fromto="0 0 0.3 0 0 0.65" size="0.16" />
      <body name="rotor2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
        <joint name="theta2" type="hinge" axis="0 0 1" armature="0.0007079681272" damping="0.0009734879554" frictionloss="0.010142467" />
      </body>
      <body name="link2" pos="0.15 0 0.65" quat="0.5 0.5 -0.5 0.5">
        <inertial pos="0.2566483629 0.01153137764 0.04317397867" mass="47.85168064" diaginertia="0.4037915641 2.906253684 2.903943713" />
        <joint name="q2" type="hinge" axis="0 0 1" range="-1.5707963267948966 2.792526803190927" damping="29.20463866" frictionloss="1.0142467" />
        <geom name="link2_geom" type="capsule" fromto="0 0 0 0.77 0 0" size="0.09" />
        <body name="rotor3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
          <joint name="theta3" type="hinge" axis="0 0 1" armature="0.0004076184949" damping="0.0005979075979" frictionloss="0.005992689943" />
        </body>
        <body name="link3" pos="0.77 0 0" quat="1.0 0 0 0">
          <inertial pos="0.2216680364 0.08581136162 -0.008479904842" mass="39.46631775" diaginertia="0.560296248 0.4949871169 0.6150244622" />
          <joint name="q3" type="hinge" axis="0 0 1" range="-2.9670597283903604 5.061454830783556" damping="14.94768995" frictionloss="0.4993908286" />
          <geom name="link3_geom" type="capsule" fromto="0 0.12 0 0.1 -0.1 0" size="0.1" />
          <body name="rotor4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
            <joint name="theta4" type="hinge" axis="0 0 1" armature="0.001" damping="0.002010595222" frictionloss="0.0340942612" />
          </body>
          <body name="link4" pos="0.1 0 0" quat="0.707106781186548 0.707106781186548 0 0">
            <inertial pos="0.06 -0.01377277814 0.3404815869" mass="26.82394197" diaginertia="0.8474706771 0.8474706771 0.288" />
            <joint name="q4" type="hinge" axis="0 0 1" range="-3.490658503988659 3.490658503988659" damping="1.005297611" frictionloss="0.426178265" />
            <geom name="link4_geom" type="capsule" fromto="0 0 0.1 0 0 0.74" size="0.06" />
            <body name="rotor5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
              <joint name="theta5" type="hinge" axis="0 0 1" armature="0.0001" damping="0.0002001188111" frictionloss="0.003750382932" />
            </body>
            <body name="link5" pos="0 0 0.74" quat="0.707106781186548 -0.707106781186548 0 0">
              <inertial pos="0.05599061332 -0.003778460648 0.08768546451" mass="8.296482061" diaginertia="0.2294238476 0.2138036775 0.04002752514" />
              <joint name="q5" type="hinge" axis="0 0 1" range="-2.443460952792061 2.443460952792061" damping="1.000594055" frictionloss="0.1250127644" />
              <geom name="link5_geom" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06" />
              <body name="rotor6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12" />
                <joint name="theta6" type="hinge" axis="0 0 1" armature="0.0001" damping="0.0001982878586" frictionloss="0.005542249478" />
              </body>
              <body name="link6" pos="0 0 0" quat="0.707106781186548 0.707106781186548 0 0">
                <inertial pos="0.05 0.04344433872 0.01" mass="4" diaginertia="0.003232891056 0.003158659253 0.0043528602" />
                <joint name="q6" type="hinge" axis="0 0 1" range="-7.853981633974483 7.853981633974483" damping="0.4957196465" frictionloss="0.09237082463" />
                <geom name="link6_geom" type="capsule" fromto="0 0 0.06 0 0 0.1" size="0.05" />
                <site name="flange" pos="0 0 0.1" quat="1.0 0 0 0" />
                <body name="payload" pos="0 0 0.1" quat="1.0 0 0 0">
                  <inertial pos="0.02616961123 -0.04910287347 0.1271812738" mass="18.37" quat="0.8401961723 0.4850940117 0.1211975427 0.2099174778" diaginertia="0.1473740197 0.1222192403 0.04474944606" />
                  <geom name="payload_leg_a" type="box" pos="0 0 0.1" size="0.04 0.04 0.1" rgba="0.6 0.6 0.65 1" quat="0.8574170885 0 0 -0.5146221297" />
                  <geom name="payload_leg_b" type="box" pos="0.05776685392 -0.1083897844 0.16" size="0.082822452229299 0.04 0.04" rgba="0.6 0.6 0.65 1" quat="0.8574170885 0 0 -0.5146221297" />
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
    <fixed name="spring1" stiffness="2446950.968" damping="503.0077014" springlength="0">
      <joint joint="q1" coef="1" />
      <joint joint="theta1" coef="-0.005728231597845602" />
    </fixed>
    <fixed name="spring2" stiffness="2444256.728" damping="851.9240442" springlength="0">
      <joint joint="q2" coef="1" />
      <joint joint="theta2" coef="-0.00570486673744203" />
    </fixed>
    <fixed name="spring3" stiffness="238356.6947" damping="131.6959785" springlength="0">
      <joint joint="q3" coef="1" />
      <joint joint="theta3" coef="-0.005220981058766391" />
    </fixed>
    <fixed name="spring4" stiffness="231476.6613" damping="33.93287908" springlength="0">
      <joint joint="q4" coef="1" />
      <joint joint="theta4" coef="-0.044238683127572016" />
    </fixed>
    <fixed name="spring5" stiffness="200963.5545" damping="24.86574693" springlength="0">
      <joint joint="q5" coef="1" />
      <joint joint="theta5" coef="-0.01456221198156682" />
    </fixed>
    <fixed name="spring6" stiffness="94190.56218" damping="6.846386501" springlength="0">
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
