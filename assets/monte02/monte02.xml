<!-- Generated from robot/src/monte02.rs by the gen_monte02 example of asa-robot; do not edit by hand.
     Chassis: planar base joints (slide x, slide y, hinge yaw) with velocity actuators;
     the simulator converts the commanded (v, omega) twist into their world-frame velocities.
     Wheels turn freely for show and do not touch the floor. Bodies carried by position servos
     (waist, head, arms, grippers) are gravity-compensated, as the real servo controllers are. -->
<mujoco model="monte02">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <default class="monte02">
      <geom contype="2" conaffinity="1" condim="4" friction="1 0.01 0.001" density="0"/>
      <site size="0.01" rgba="1 0.2 0.2 0.5" group="3"/>
      <default class="monte02_visual">
        <geom contype="0" conaffinity="0" group="1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="link_base" pos="0 0 0" childclass="monte02">
      <joint name="joint_chassis_x" type="slide" axis="1 0 0"/>
      <joint name="joint_chassis_y" type="slide" axis="0 1 0"/>
      <joint name="joint_chassis_yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0.17" mass="40" diaginertia="0.7253333333333334 1.2373333333333334 1.5786666666666669"/>
      <geom type="box" size="0.28 0.2 0.12" pos="0 0 0.17" rgba="0.18 0.18 0.2 1"/>
      <geom type="cylinder" size="0.1 0.055" pos="0 0 0.345" rgba="0.55 0.57 0.6 1"/>
      <geom type="sphere" size="0.03" pos="0.22 0 0.03" rgba="0.05 0.05 0.06 1" class="monte02_visual"/>
      <geom type="sphere" size="0.03" pos="-0.22 0 0.03" rgba="0.05 0.05 0.06 1" class="monte02_visual"/>
      <body name="link_chassis_left_wheel" pos="0 0.225 0.08">
        <joint name="joint_chassis_left_wheel" type="hinge" axis="0 1 0" limited="false" damping="0.5" armature="0.01"/>
        <inertial pos="0 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" mass="1.5" diaginertia="0.0026 0.0026 0.0048"/>
        <geom type="cylinder" size="0.08 0.02" pos="0 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" rgba="0.05 0.05 0.06 1" class="monte02_visual"/>
      </body>
      <body name="link_chassis_right_wheel" pos="0 -0.225 0.08">
        <joint name="joint_chassis_right_wheel" type="hinge" axis="0 1 0" limited="false" damping="0.5" armature="0.01"/>
        <inertial pos="0 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" mass="1.5" diaginertia="0.0026 0.0026 0.0048"/>
        <geom type="cylinder" size="0.08 0.02" pos="0 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" rgba="0.05 0.05 0.06 1" class="monte02_visual"/>
      </body>
      <body name="link_w1_waist" pos="0 0 0.4" gravcomp="1">
        <joint name="joint_w1_waist_yaw" type="hinge" axis="0 0 1" range="-1 1" damping="50" armature="0.5"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.00256 0.00256 0.00256"/>
        <geom type="sphere" size="0.08" pos="0 0 0" rgba="0.55 0.57 0.6 1" class="monte02_visual"/>
        <body name="link_w2_waist" pos="0 0 0" gravcomp="1">
          <joint name="joint_w2_waist_pitch" type="hinge" axis="0 1 0" range="-0.3 0.8" damping="50" armature="0.5"/>
          <inertial pos="0 0 0" mass="1" diaginertia="0.00256 0.00256 0.00256"/>
          <geom type="sphere" size="0.08" pos="0 0 0" rgba="0.55 0.57 0.6 1" class="monte02_visual"/>
          <body name="link_w3_torso" pos="0 0 0" gravcomp="1">
            <joint name="joint_w3_waist_roll" type="hinge" axis="1 0 0" range="-0.3 0.3" damping="50" armature="0.5"/>
            <inertial pos="0 0 0.55" mass="15" diaginertia="0.7744999999999999 0.6845 0.23399999999999999"/>
            <geom type="box" size="0.12 0.18 0.35" pos="0 0 0.55" rgba="0.92 0.92 0.94 1"/>
            <geom type="cylinder" size="0.08 0.1" pos="0 0 0.1" rgba="0.55 0.57 0.6 1"/>
            <geom type="cylinder" size="0.04 0.075" pos="0 0 0.975" rgba="0.55 0.57 0.6 1" class="monte02_visual"/>
            <geom type="box" size="0.005 0.1 0.04" pos="0.121 0 0.75" rgba="0.1 0.45 0.85 1" class="monte02_visual"/>
            <body name="link_h1_neck" pos="0 0 1.05" gravcomp="1">
              <joint name="joint_h1_head_yaw" type="hinge" axis="0 0 1" range="-1.3 1.3" damping="1" armature="0.05"/>
              <inertial pos="0 0 0.05" mass="0.4" diaginertia="0.0004933333333333334 0.0004933333333333334 0.00032"/>
              <geom type="cylinder" size="0.04 0.05" pos="0 0 0.05" rgba="0.55 0.57 0.6 1" class="monte02_visual"/>
              <body name="link_h2_head" pos="0 0 0.1" gravcomp="1">
                <joint name="joint_h2_head_pitch" type="hinge" axis="0 1 0" range="-1 0.8" damping="1" armature="0.05"/>
                <inertial pos="0.02 0 0.02" mass="1.5" diaginertia="0.0101 0.0081 0.0101"/>
                <geom type="box" size="0.09 0.11 0.09" pos="0.02 0 0.02" rgba="0.92 0.92 0.94 1"/>
                <geom type="box" size="0.01 0.09 0.03" pos="0.11 0 0.03" rgba="0.05 0.05 0.06 1" class="monte02_visual"/>
                <body name="link_head_camera" pos="0.12 0 0.03" gravcomp="1">
                  <camera name="head_camera" pos="0 0 0" xyaxes="0 -1 0 0 0 1" fovy="55" resolution="640 480"/>
                </body>
              </body>
            </body>
            <body name="link_l0_arm_base" pos="0 0.05 0.8" quat="0.7071067811865476 -0.7071067811865475 0 0" gravcomp="1">
              <inertial pos="0 0 0.1665" mass="1.5" diaginertia="0.014995500000000002 0.014995500000000002 0.00226875"/>
              <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1" class="monte02_visual"/>
              <geom type="cylinder" size="0.055 0.1665" pos="0 0 0.1665" rgba="0.92 0.92 0.94 1" class="monte02_visual"/>
              <body name="link_l1_shoulder" pos="0 0 0.333" gravcomp="1">
                <joint name="joint_l1_shoulder_pitch" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="30" armature="0.1"/>
                <inertial pos="0 0 0" mass="2.7" diaginertia="0.0038879999999999995 0.0038879999999999995 0.0038879999999999995"/>
                <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                <body name="link_l2_shoulder" pos="0 0 0" quat="0.7071067811865476 -0.7071067811865475 0 0" gravcomp="1">
                  <joint name="joint_l2_shoulder_roll" type="hinge" axis="0 0 1" range="-1.7628 1.7628" damping="30" armature="0.1"/>
                  <inertial pos="0 -0.158 0" quat="0.7071067811865476 0.7071067811865475 0 0" mass="2.7" diaginertia="0.024509475000000003 0.024509475000000003 0.004083750000000001"/>
                  <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                  <geom type="cylinder" size="0.055 0.158" pos="0 -0.158 0" quat="0.7071067811865476 0.7071067811865475 0 0" rgba="0.92 0.92 0.94 1"/>
                  <body name="link_l3_upper_arm" pos="0 -0.316 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                    <joint name="joint_l3_shoulder_yaw" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="15" armature="0.1"/>
                    <inertial pos="0.04125 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" mass="2" diaginertia="0.002646875 0.002646875 0.003025"/>
                    <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                    <geom type="cylinder" size="0.055 0.04125" pos="0.04125 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" rgba="0.55 0.57 0.6 1"/>
                    <body name="link_l4_elbow" pos="0.0825 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                      <joint name="joint_l4_elbow_pitch" type="hinge" axis="0 0 1" range="-3.0718 -0.0698" damping="15" armature="0.1"/>
                      <inertial pos="-0.04125 0.192 0" quat="0.7071067811865476 -0.6913315798346291 -0.1485282691050961 0.000000000000000013877787807814457" mass="2" diaginertia="0.027222875000000004 0.027222875000000004 0.003025"/>
                      <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                      <geom type="cylinder" size="0.055 0.19638116635767291" pos="-0.04125 0.192 0" quat="0.7071067811865476 -0.6913315798346291 -0.1485282691050961 0.000000000000000013877787807814457" rgba="0.92 0.92 0.94 1"/>
                      <body name="link_l5_forearm" pos="-0.0825 0.384 0" quat="0.7071067811865476 -0.7071067811865475 0 0" gravcomp="1">
                        <joint name="joint_l5_forearm_roll" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="3" armature="0.1"/>
                        <inertial pos="0 0 0" mass="2" diaginertia="0.0028799999999999997 0.0028799999999999997 0.0028799999999999997"/>
                        <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                        <body name="link_l6_wrist" pos="0 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                          <joint name="joint_l6_wrist_pitch" type="hinge" axis="0 0 1" range="-0.0175 3.7525" damping="3" armature="0.1"/>
                          <inertial pos="0.044 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" mass="1" diaginertia="0.0014015833333333335 0.0014015833333333335 0.0015125"/>
                          <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                          <geom type="cylinder" size="0.055 0.044" pos="0.044 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" rgba="0.92 0.92 0.94 1"/>
                          <body name="link_l7_flange" pos="0.088 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                            <joint name="joint_l7_wrist_roll" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="1.5" armature="0.1"/>
                            <inertial pos="0 0 0.0535" mass="0.5" diaginertia="0.0008551666666666667 0.0008551666666666667 0.00075625"/>
                            <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                            <geom type="cylinder" size="0.055 0.0535" pos="0 0 0.0535" rgba="0.55 0.57 0.6 1"/>
                            <body name="link_l_hand" pos="0 0 0.107" quat="0.9238795325112867 0 0 -0.3826834323650898" gravcomp="1">
                              <inertial pos="0 0 0.03" mass="0.6" diaginertia="0.0017999999999999997 0.00036 0.0017999999999999997"/>
                              <geom type="box" size="0.03 0.09 0.03" pos="0 0 0.03" rgba="0.92 0.92 0.94 1"/>
                              <body name="link_l_finger_b" pos="0 0 0" gravcomp="1">
                                <joint name="joint_l_gripper_centre" type="slide" axis="0 -1 0" range="0 0.05" damping="2" armature="0.01"/>
                                <inertial pos="0 -0.01 0.08" mass="0.05" diaginertia="0.000012083333333333335 0.000012083333333333335 0.0000033333333333333337"/>
                                <geom type="box" size="0.01 0.01 0.025" pos="0 -0.01 0.08" rgba="0.18 0.18 0.2 1"/>
                                <body name="link_l_finger_a" pos="0 0 0" gravcomp="1">
                                  <joint name="joint_l_gripper" type="slide" axis="0 1 0" range="0 0.1" damping="2" armature="0.01"/>
                                  <inertial pos="0 0.01 0.08" mass="0.05" diaginertia="0.000012083333333333335 0.000012083333333333335 0.0000033333333333333337"/>
                                  <geom type="box" size="0.01 0.01 0.025" pos="0 0.01 0.08" rgba="0.18 0.18 0.2 1"/>
                                </body>
                              </body>
                              <body name="link_l_tcp" pos="0 0 0.1034" gravcomp="1">
                                <site name="left_tcp" pos="0 0 0"/>
                              </body>
                              <body name="link_l_wrist_camera" pos="0.05 0 0.03" quat="0.7071067811865476 0 -0.7071067811865475 0" gravcomp="1">
                                <geom type="box" size="0.01 0.03 0.012" pos="0 0 0" rgba="0.05 0.05 0.06 1" class="monte02_visual"/>
                                <camera name="left_wrist_camera" pos="0 0 0" xyaxes="0 -1 0 0 0 1" fovy="55" resolution="640 480"/>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="link_r0_arm_base" pos="0 -0.05 0.8" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
              <inertial pos="0 0 0.1665" mass="1.5" diaginertia="0.014995500000000002 0.014995500000000002 0.00226875"/>
              <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1" class="monte02_visual"/>
              <geom type="cylinder" size="0.055 0.1665" pos="0 0 0.1665" rgba="0.92 0.92 0.94 1" class="monte02_visual"/>
              <body name="link_r1_shoulder" pos="0 0 0.333" gravcomp="1">
                <joint name="joint_r1_shoulder_pitch" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="30" armature="0.1"/>
                <inertial pos="0 0 0" mass="2.7" diaginertia="0.0038879999999999995 0.0038879999999999995 0.0038879999999999995"/>
                <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                <body name="link_r2_shoulder" pos="0 0 0" quat="0.7071067811865476 -0.7071067811865475 0 0" gravcomp="1">
                  <joint name="joint_r2_shoulder_roll" type="hinge" axis="0 0 1" range="-1.7628 1.7628" damping="30" armature="0.1"/>
                  <inertial pos="0 -0.158 0" quat="0.7071067811865476 0.7071067811865475 0 0" mass="2.7" diaginertia="0.024509475000000003 0.024509475000000003 0.004083750000000001"/>
                  <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                  <geom type="cylinder" size="0.055 0.158" pos="0 -0.158 0" quat="0.7071067811865476 0.7071067811865475 0 0" rgba="0.92 0.92 0.94 1"/>
                  <body name="link_r3_upper_arm" pos="0 -0.316 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                    <joint name="joint_r3_shoulder_yaw" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="15" armature="0.1"/>
                    <inertial pos="0.04125 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" mass="2" diaginertia="0.002646875 0.002646875 0.003025"/>
                    <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                    <geom type="cylinder" size="0.055 0.04125" pos="0.04125 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" rgba="0.55 0.57 0.6 1"/>
                    <body name="link_r4_elbow" pos="0.0825 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                      <joint name="joint_r4_elbow_pitch" type="hinge" axis="0 0 1" range="-3.0718 -0.0698" damping="15" armature="0.1"/>
                      <inertial pos="-0.04125 0.192 0" quat="0.7071067811865476 -0.6913315798346291 -0.1485282691050961 0.000000000000000013877787807814457" mass="2" diaginertia="0.027222875000000004 0.027222875000000004 0.003025"/>
                      <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                      <geom type="cylinder" size="0.055 0.19638116635767291" pos="-0.04125 0.192 0" quat="0.7071067811865476 -0.6913315798346291 -0.1485282691050961 0.000000000000000013877787807814457" rgba="0.92 0.92 0.94 1"/>
                      <body name="link_r5_forearm" pos="-0.0825 0.384 0" quat="0.7071067811865476 -0.7071067811865475 0 0" gravcomp="1">
                        <joint name="joint_r5_forearm_roll" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="3" armature="0.1"/>
                        <inertial pos="0 0 0" mass="2" diaginertia="0.0028799999999999997 0.0028799999999999997 0.0028799999999999997"/>
                        <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                        <body name="link_r6_wrist" pos="0 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                          <joint name="joint_r6_wrist_pitch" type="hinge" axis="0 0 1" range="-0.0175 3.7525" damping="3" armature="0.1"/>
                          <inertial pos="0.044 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" mass="1" diaginertia="0.0014015833333333335 0.0014015833333333335 0.0015125"/>
                          <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                          <geom type="cylinder" size="0.055 0.044" pos="0.044 0 0" quat="0.7071067811865476 0 0.7071067811865475 0" rgba="0.92 0.92 0.94 1"/>
                          <body name="link_r7_flange" pos="0.088 0 0" quat="0.7071067811865476 0.7071067811865475 0 0" gravcomp="1">
                            <joint name="joint_r7_wrist_roll" type="hinge" axis="0 0 1" range="-2.8973 2.8973" damping="1.5" armature="0.1"/>
                            <inertial pos="0 0 0.0535" mass="0.5" diaginertia="0.0008551666666666667 0.0008551666666666667 0.00075625"/>
                            <geom type="sphere" size="0.06" pos="0 0 0" rgba="0.18 0.18 0.2 1"/>
                            <geom type="cylinder" size="0.055 0.0535" pos="0 0 0.0535" rgba="0.55 0.57 0.6 1"/>
                            <body name="link_r_hand" pos="0 0 0.107" quat="0.9238795325112867 0 0 -0.3826834323650898" gravcomp="1">
                              <inertial pos="0 0 0.03" mass="0.6" diaginertia="0.0017999999999999997 0.00036 0.0017999999999999997"/>
                              <geom type="box" size="0.03 0.09 0.03" pos="0 0 0.03" rgba="0.92 0.92 0.94 1"/>
                              <body name="link_r_finger_b" pos="0 0 0" gravcomp="1">
                                <joint name="joint_r_gripper_centre" type="slide" axis="0 -1 0" range="0 0.05" damping="2" armature="0.01"/>
                                <inertial pos="0 -0.01 0.08" mass="0.05" diaginertia="0.000012083333333333335 0.000012083333333333335 0.0000033333333333333337"/>
                                <geom type="box" size="0.01 0.01 0.025" pos="0 -0.01 0.08" rgba="0.18 0.18 0.2 1"/>
                                <body name="link_r_finger_a" pos="0 0 0" gravcomp="1">
                                  <joint name="joint_r_gripper" type="slide" axis="0 1 0" range="0 0.1" damping="2" armature="0.01"/>
                                  <inertial pos="0 0.01 0.08" mass="0.05" diaginertia="0.000012083333333333335 0.000012083333333333335 0.0000033333333333333337"/>
                                  <geom type="box" size="0.01 0.01 0.025" pos="0 0.01 0.08" rgba="0.18 0.18 0.2 1"/>
                                </body>
                              </body>
                              <body name="link_r_tcp" pos="0 0 0.1034" gravcomp="1">
                                <site name="right_tcp" pos="0 0 0"/>
                              </body>
                              <body name="link_r_wrist_camera" pos="0.05 0 0.03" quat="0.7071067811865476 0 -0.7071067811865475 0" gravcomp="1">
                                <geom type="box" size="0.01 0.03 0.012" pos="0 0 0" rgba="0.05 0.05 0.06 1" class="monte02_visual"/>
                                <camera name="right_wrist_camera" pos="0 0 0" xyaxes="0 -1 0 0 0 1" fovy="55" resolution="640 480"/>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="joint_l_gripper_centre" joint2="joint_l_gripper" polycoef="0 0.5 0 0 0" solref="0.005 1"/>
    <joint joint1="joint_r_gripper_centre" joint2="joint_r_gripper" polycoef="0 0.5 0 0 0" solref="0.005 1"/>
  </equality>
  <actuator>
    <velocity name="joint_chassis_x" joint="joint_chassis_x" kv="3000" ctrlrange="-1 1"/>
    <velocity name="joint_chassis_y" joint="joint_chassis_y" kv="3000" ctrlrange="-1 1"/>
    <velocity name="joint_chassis_yaw" joint="joint_chassis_yaw" kv="1500" ctrlrange="-2 2"/>
    <position name="joint_w1_waist_yaw" joint="joint_w1_waist_yaw" kp="6000" kv="300" ctrlrange="-1 1" forcerange="-300 300"/>
    <position name="joint_w2_waist_pitch" joint="joint_w2_waist_pitch" kp="6000" kv="300" ctrlrange="-0.3 0.8" forcerange="-300 300"/>
    <position name="joint_w3_waist_roll" joint="joint_w3_waist_roll" kp="6000" kv="300" ctrlrange="-0.3 0.3" forcerange="-300 300"/>
    <position name="joint_h1_head_yaw" joint="joint_h1_head_yaw" kp="60" kv="4" ctrlrange="-1.3 1.3" forcerange="-20 20"/>
    <position name="joint_h2_head_pitch" joint="joint_h2_head_pitch" kp="60" kv="4" ctrlrange="-1 0.8" forcerange="-20 20"/>
    <position name="joint_l1_shoulder_pitch" joint="joint_l1_shoulder_pitch" kp="1500" kv="30" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
    <position name="joint_l2_shoulder_roll" joint="joint_l2_shoulder_roll" kp="1500" kv="30" ctrlrange="-1.7628 1.7628" forcerange="-87 87"/>
    <position name="joint_l3_shoulder_yaw" joint="joint_l3_shoulder_yaw" kp="800" kv="15" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
    <position name="joint_l4_elbow_pitch" joint="joint_l4_elbow_pitch" kp="800" kv="15" ctrlrange="-3.0718 -0.0698" forcerange="-87 87"/>
    <position name="joint_l5_forearm_roll" joint="joint_l5_forearm_roll" kp="200" kv="3" ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <position name="joint_l6_wrist_pitch" joint="joint_l6_wrist_pitch" kp="200" kv="3" ctrlrange="-0.0175 3.7525" forcerange="-12 12"/>
    <position name="joint_l7_wrist_roll" joint="joint_l7_wrist_roll" kp="100" kv="1.5" ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <position name="joint_l_gripper" joint="joint_l_gripper" kp="400" kv="2" ctrlrange="0 0.1" forcerange="-70 70"/>
    <position name="joint_r1_shoulder_pitch" joint="joint_r1_shoulder_pitch" kp="1500" kv="30" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
    <position name="joint_r2_shoulder_roll" joint="joint_r2_shoulder_roll" kp="1500" kv="30" ctrlrange="-1.7628 1.7628" forcerange="-87 87"/>
    <position name="joint_r3_shoulder_yaw" joint="joint_r3_shoulder_yaw" kp="800" kv="15" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
    <position name="joint_r4_elbow_pitch" joint="joint_r4_elbow_pitch" kp="800" kv="15" ctrlrange="-3.0718 -0.0698" forcerange="-87 87"/>
    <position name="joint_r5_forearm_roll" joint="joint_r5_forearm_roll" kp="200" kv="3" ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <position name="joint_r6_wrist_pitch" joint="joint_r6_wrist_pitch" kp="200" kv="3" ctrlrange="-0.0175 3.7525" forcerange="-12 12"/>
    <position name="joint_r7_wrist_roll" joint="joint_r7_wrist_roll" kp="100" kv="1.5" ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <position name="joint_r_gripper" joint="joint_r_gripper" kp="400" kv="2" ctrlrange="0 0.1" forcerange="-70 70"/>
  </actuator>
  <custom>
    <numeric name="velocity_limit/joint_chassis_left_wheel" data="20"/>
    <numeric name="velocity_limit/joint_chassis_right_wheel" data="20"/>
    <numeric name="velocity_limit/joint_w1_waist_yaw" data="0.5"/>
    <numeric name="velocity_limit/joint_w2_waist_pitch" data="0.5"/>
    <numeric name="velocity_limit/joint_w3_waist_roll" data="0.5"/>
    <numeric name="velocity_limit/joint_h1_head_yaw" data="2"/>
    <numeric name="velocity_limit/joint_h2_head_pitch" data="2"/>
    <numeric name="velocity_limit/joint_l1_shoulder_pitch" data="2.175"/>
    <numeric name="velocity_limit/joint_l2_shoulder_roll" data="2.175"/>
    <numeric name="velocity_limit/joint_l3_shoulder_yaw" data="2.175"/>
    <numeric name="velocity_limit/joint_l4_elbow_pitch" data="2.175"/>
    <numeric name="velocity_limit/joint_l5_forearm_roll" data="2.61"/>
    <numeric name="velocity_limit/joint_l6_wrist_pitch" data="2.61"/>
    <numeric name="velocity_limit/joint_l7_wrist_roll" data="2.61"/>
    <numeric name="velocity_limit/joint_l_gripper_centre" data="0.1"/>
    <numeric name="velocity_limit/joint_l_gripper" data="0.2"/>
    <numeric name="velocity_limit/joint_r1_shoulder_pitch" data="2.175"/>
    <numeric name="velocity_limit/joint_r2_shoulder_roll" data="2.175"/>
    <numeric name="velocity_limit/joint_r3_shoulder_yaw" data="2.175"/>
    <numeric name="velocity_limit/joint_r4_elbow_pitch" data="2.175"/>
    <numeric name="velocity_limit/joint_r5_forearm_roll" data="2.61"/>
    <numeric name="velocity_limit/joint_r6_wrist_pitch" data="2.61"/>
    <numeric name="velocity_limit/joint_r7_wrist_roll" data="2.61"/>
    <numeric name="velocity_limit/joint_r_gripper_centre" data="0.1"/>
    <numeric name="velocity_limit/joint_r_gripper" data="0.2"/>
  </custom>
</mujoco>
