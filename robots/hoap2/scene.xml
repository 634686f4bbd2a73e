<!-- GENERATED from hoap2.xml by `python -m hoapexp.robot.scene`: do not edit by hand.
     The robot on a flat floor, with lights and a tracking camera. -->
<!--
  Fujitsu HOAP-2 humanoid (25 joints, 7.16 kg), written from the numbers in the shared specs/hoap2.md
  and the tables of README.md. Frames: x forward, y left, z up, metres, radians.
  See README.md for where every number comes from.
-->
<mujoco model="hoap2 scene">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="hoap2">
      <joint type="hinge" damping="0.05" armature="0.01"/>
      <position kp="300" kv="2" forcerange="-9 9"/>
      <!-- Link geoms collide with the floor only (contype 2 is in the floor's conaffinity), never with
           each other: the real robot's links touch only when it is already broken. -->
      <geom contype="2" conaffinity="0" friction="1 0.005 0.0001" rgba="0.75 0.76 0.80 1"/>
      <site group="4" rgba="1 0.3 0.3 0.5"/>
      <default class="dark">
        <geom rgba="0.25 0.27 0.32 1"/>
      </default>
      <default class="foot">
        <!-- Feet collide with the floor and with each other (contype/conaffinity bit 1). -->
        <geom type="box" size="0.0475 0.0325 0.0195" pos="0 0 -0.0155" contype="1" conaffinity="1"
              friction="1 0.005 0.0001" rgba="0.25 0.27 0.32 1"/>
      </default>
      <default class="touch">
        <!-- A box-floor contact sits at the box's corners: the sensor zone is 2 mm larger
             than the sole in x and y, and +/-6 mm about the sole plane, so corner contacts fall inside. -->
        <site type="box" size="0.0495 0.0345 0.006" pos="0 0 -0.035" rgba="0.2 0.9 0.2 0.3"/>
      </default>

      <!-- One class per joint kind: the joint's axis and range, and the actuator's ctrlrange = that
           range. Right-side roll/yaw classes carry the mirrored range [-hi, -lo]. -->
      <default class="waist">
        <joint axis="0 -1 0" range="-0.017 1.571"/>
        <position ctrlrange="-0.017 1.571"/>
      </default>
      <default class="hip_yaw_l">
        <joint axis="0 0 1" range="-0.541 1.588"/>
        <position ctrlrange="-0.541 1.588"/>
      </default>
      <default class="hip_yaw_r">
        <joint axis="0 0 1" range="-1.588 0.541"/>
        <position ctrlrange="-1.588 0.541"/>
      </default>
      <default class="hip_pitch">
        <joint axis="0 1 0" range="-1.431 1.239"/>
        <position ctrlrange="-1.431 1.239"/>
      </default>
      <default class="hip_roll_l">
        <joint axis="1 0 0" range="-0.367 0.541"/>
        <position ctrlrange="-0.367 0.541"/>
      </default>
      <default class="hip_roll_r">
        <joint axis="1 0 0" range="-0.541 0.367"/>
        <position ctrlrange="-0.541 0.367"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-0.017 2.269"/>
        <position ctrlrange="-0.017 2.269"/>
      </default>
      <default class="ankle_pitch">
        <joint axis="0 1 0" range="-1.065 1.065"/>
        <position ctrlrange="-1.065 1.065"/>
      </default>
      <default class="ankle_roll">
        <joint axis="1 0 0" range="-0.436 0.436"/>
        <position ctrlrange="-0.436 0.436"/>
      </default>
      <default class="shoulder_pitch">
        <joint axis="0 -1 0" range="-1.588 2.635"/>
        <position ctrlrange="-1.588 2.635"/>
      </default>
      <default class="shoulder_roll_l">
        <joint axis="1 0 0" range="-0.0175 1.676"/>
        <position ctrlrange="-0.0175 1.676"/>
      </default>
      <default class="shoulder_roll_r">
        <joint axis="1 0 0" range="-1.676 0.0175"/>
        <position ctrlrange="-1.676 0.0175"/>
      </default>
      <default class="arm_yaw">
        <joint axis="0 0 1" range="-1.588 1.588"/>
        <position ctrlrange="-1.588 1.588"/>
      </default>
      <default class="elbow">
        <joint axis="0 1 0" range="-2.007 0.017"/>
        <position ctrlrange="-2.007 0.017"/>
      </default>
      <default class="hand">
        <joint axis="0 0 1" range="-1.047 1.047"/>
        <position ctrlrange="-1.047 1.047"/>
      </default>
      <default class="neck_pan">
        <joint axis="0 0 1" range="-1.047 1.047"/>
        <position ctrlrange="-1.047 1.047"/>
      </default>
      <default class="neck_tilt">
        <joint axis="0 1 0" range="-0.262 1.047"/>
        <position ctrlrange="-0.262 1.047"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Torso origin = waist joint. Height 0.2779 puts the soles on z = 0 at the home pose. -->
    <body name="base_link" pos="0 0 0.2779" childclass="hoap2">
      <freejoint name="root"/>
      <inertial pos="-0.034 0 -0.030" mass="0.498" diaginertia="7.678e-04 2.698e-04 9.047e-04"/>
      <geom name="waist" type="box" size="0.035 0.065 0.015" pos="-0.034 0 -0.040" class="dark"/>

      <body name="torso">
        <joint name="body_joint_1" class="waist"/>
        <!-- Torso box + backpack behind it, mass split by volume; their joint COM is at x = -0.034. -->
        <inertial pos="-0.034 0 0.035" mass="2.376" diaginertia="7.123e-03 8.820e-03 8.807e-03"/>
        <geom name="chest" type="box" size="0.050 0.067 0.0675" pos="-0.003 0 0.035"/>
        <geom name="backpack" type="box" size="0.0315 0.067 0.0665" pos="-0.0845 0 0.035" class="dark"/>
        <!-- IMU at the standing centre of mass (home pose, measured: -0.030, 0, -0.034 in the torso). -->
        <site name="imu" pos="-0.030 0 -0.034" size="0.01"/>

        <body name="head_link1" pos="-0.034 0 0.090">
          <joint name="head_joint_1" class="neck_pan"/>
          <inertial pos="0 0 0.03" mass="0.021" diaginertia="7.481e-06 7.481e-06 2.363e-06"/>
          <geom name="neck" type="cylinder" size="0.015 0.03" pos="0 0 0.03" class="dark"/>
          <body name="head_link2" pos="0 0 0.081">
            <joint name="head_joint_2" class="neck_tilt"/>
            <inertial pos="0.005 0 0.01" mass="0.067" diaginertia="4.746e-05 4.746e-05 5.472e-05"/>
            <geom name="head" type="box" size="0.035 0.035 0.03" pos="0.005 0 0.01"/>
          </body>
        </body>

        <body name="larm_link1" pos="-0.034 0.0995 0.090">
          <joint name="larm_joint_1" class="shoulder_pitch"/>
          <inertial pos="0 0 0" mass="0.199" diaginertia="5.307e-05 5.307e-05 5.307e-05"/>
          <geom name="lshoulder" type="box" size="0.02 0.02 0.02" class="dark"/>
          <body name="larm_link2">
            <joint name="larm_joint_2" class="shoulder_roll_l"/>
            <inertial pos="0 0 -0.02" mass="0.201" diaginertia="5.360e-05 5.360e-05 5.360e-05"/>
            <body name="larm_link3">
              <joint name="larm_joint_3" class="arm_yaw"/>
              <inertial pos="0 0 -0.06" mass="0.218" diaginertia="1.453e-04 1.453e-04 5.813e-05"/>
              <geom name="lupperarm" type="capsule" size="0.02" fromto="0 0 -0.02 0 0 -0.09"/>
              <body name="larm_link4" pos="0 0 -0.101">
                <joint name="larm_joint_4" class="elbow"/>
                <inertial pos="0 0 -0.05" mass="0.168" diaginertia="1.358e-04 1.358e-04 4.480e-05"/>
                <geom name="lforearm" type="capsule" size="0.018" fromto="0 0 -0.01 0 0 -0.085"/>
                <body name="larm_link5" pos="0 0 -0.100">
                  <joint name="larm_joint_5" class="hand"/>
                  <inertial pos="0 0 -0.025" mass="0.047" diaginertia="1.332e-05 1.332e-05 7.050e-06"/>
                  <geom name="lhand" type="box" size="0.015 0.012 0.025" pos="0 0 -0.025" class="dark"/>
                  <site name="lhand_site" pos="0 0 0" size="0.006"/>
                </body>
              </body>
            </body>
          </body>
        </body>

        <body name="rarm_link1" pos="-0.034 -0.0995 0.090">
          <joint name="rarm_joint_1" class="shoulder_pitch"/>
          <inertial pos="0 0 0" mass="0.199" diaginertia="5.307e-05 5.307e-05 5.307e-05"/>
          <geom name="rshoulder" type="box" size="0.02 0.02 0.02" class="dark"/>
          <body name="rarm_link2">
            <joint name="rarm_joint_2" class="shoulder_roll_r"/>
            <inertial pos="0 0 -0.02" mass="0.201" diaginertia="5.360e-05 5.360e-05 5.360e-05"/>
            <body name="rarm_link3">
              <joint name="rarm_joint_3" class="arm_yaw"/>
              <inertial pos="0 0 -0.06" mass="0.218" diaginertia="1.453e-04 1.453e-04 5.813e-05"/>
              <geom name="rupperarm" type="capsule" size="0.02" fromto="0 0 -0.02 0 0 -0.09"/>
              <body name="rarm_link4" pos="0 0 -0.101">
                <joint name="rarm_joint_4" class="elbow"/>
                <inertial pos="0 0 -0.05" mass="0.168" diaginertia="1.358e-04 1.358e-04 4.480e-05"/>
                <geom name="rforearm" type="capsule" size="0.018" fromto="0 0 -0.01 0 0 -0.085"/>
                <body name="rarm_link5" pos="0 0 -0.100">
                  <joint name="rarm_joint_5" class="hand"/>
                  <inertial pos="0 0 -0.025" mass="0.047" diaginertia="1.332e-05 1.332e-05 7.050e-06"/>
                  <geom name="rhand" type="box" size="0.015 0.012 0.025" pos="0 0 -0.025" class="dark"/>
                  <site name="rhand_site" pos="0 0 0" size="0.006"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Legs: hip yaw, then hip PITCH (joint 3), then hip roll (joint 2); all three axes meet at the
           hip centre. Knee 0.100 below the hip centre, ankle 0.100 below the knee, sole 0.035 below. -->
      <body name="lleg_link1" pos="-0.034 0.039 -0.055">
        <joint name="lleg_joint_1" class="hip_yaw_l"/>
        <inertial pos="0 0 0.01" mass="0.039" diaginertia="4.225e-06 4.225e-06 5.850e-06"/>
        <body name="lleg_link3">
          <joint name="lleg_joint_3" class="hip_pitch"/>
          <inertial pos="0 0 -0.01" mass="0.439" diaginertia="1.829e-04 1.829e-04 1.829e-04"/>
          <geom name="lhip" type="box" size="0.025 0.025 0.025" class="dark"/>
          <body name="lleg_link2">
            <joint name="lleg_joint_2" class="hip_roll_l"/>
            <inertial pos="0 0 -0.05" mass="0.173" diaginertia="1.734e-04 1.672e-04 5.226e-05"/>
            <geom name="lthigh" type="box" size="0.02 0.0225 0.035" pos="0 0 -0.055"/>
            <body name="lleg_link4" pos="0 0 -0.100">
              <joint name="lleg_joint_4" class="knee"/>
              <inertial pos="0 0 -0.05" mass="0.286" diaginertia="3.104e-04 2.979e-04 1.317e-04"/>
              <geom name="lshank" type="box" size="0.025 0.0275 0.035" pos="0 0 -0.05"/>
              <body name="lleg_link5" pos="0 0 -0.100">
                <joint name="lleg_joint_5" class="ankle_pitch"/>
                <inertial pos="0 0 0" mass="0.171" diaginertia="5.166e-05 4.560e-05 5.166e-05"/>
                <geom name="lankle" type="box" size="0.02 0.0225 0.012" class="dark"/>
                <body name="lleg_link6">
                  <joint name="lleg_joint_6" class="ankle_roll"/>
                  <!-- Foot 0.137 + sole force sensor 0.020. -->
                  <inertial pos="0 0 -0.02" mass="0.157" diaginertia="7.518e-05 1.380e-04 1.734e-04"/>
                  <geom name="lfoot" class="foot"/>
                  <site name="lfoot_sole" pos="0 0 -0.035" size="0.005"/>
                  <site name="lfoot_touch_site" class="touch"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="rleg_link1" pos="-0.034 -0.039 -0.055">
        <joint name="rleg_joint_1" class="hip_yaw_r"/>
        <inertial pos="0 0 0.01" mass="0.039" diaginertia="4.225e-06 4.225e-06 5.850e-06"/>
        <body name="rleg_link3">
          <joint name="rleg_joint_3" class="hip_pitch"/>
          <inertial pos="0 0 -0.01" mass="0.439" diaginertia="1.829e-04 1.829e-04 1.829e-04"/>
          <geom name="rhip" type="box" size="0.025 0.025 0.025" class="dark"/>
          <body name="rleg_link2">
            <joint name="rleg_joint_2" class="hip_roll_r"/>
            <inertial pos="0 0 -0.05" mass="0.173" diaginertia="1.734e-04 1.672e-04 5.226e-05"/>
            <geom name="rthigh" type="box" size="0.02 0.0225 0.035" pos="0 0 -0.055"/>
            <body name="rleg_link4" pos="0 0 -0.100">
              <joint name="rleg_joint_4" class="knee"/>
              <inertial pos="0 0 -0.05" mass="0.286" diaginertia="3.104e-04 2.979e-04 1.317e-04"/>
              <geom name="rshank" type="box" size="0.025 0.0275 0.035" pos="0 0 -0.05"/>
              <body name="rleg_link5" pos="0 0 -0.100">
                <joint name="rleg_joint_5" class="ankle_pitch"/>
                <inertial pos="0 0 0" mass="0.171" diaginertia="5.166e-05 4.560e-05 5.166e-05"/>
                <geom name="rankle" type="box" size="0.02 0.0225 0.012" class="dark"/>
                <body name="rleg_link6">
                  <joint name="rleg_joint_6" class="ankle_roll"/>
                  <inertial pos="0 0 -0.02" mass="0.157" diaginertia="7.518e-05 1.380e-04 1.734e-04"/>
                  <geom name="rfoot" class="foot"/>
                  <site name="rfoot_sole" pos="0 0 -0.035" size="0.005"/>
                  <site name="rfoot_touch_site" class="touch"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <light pos="0 0 2.5" dir="0 0 -1" directional="true"/>
    <!-- Floor: contype 1 meets the feet, conaffinity 3 also catches the links (contype 2) in a fall. -->
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="1" conaffinity="3"
          friction="1 0.005 0.0001"/>
    <!-- Follows the centre of mass of the whole scene (only the robot moves), from the front left. -->
    <camera name="track" mode="trackcom" pos="0.6 0.6 0.45" xyaxes="-0.707 0.707 0 -0.162 -0.162 0.973"/>
  </worldbody>

  <statistic center="0 0 0.25" extent="0.6"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="140" elevation="-20" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <actuator>
    <!-- Canonical order (Recording.q columns); the names equal the joint names. -->
    <position name="body_joint_1" joint="body_joint_1" class="waist"/>
    <position name="lleg_joint_1" joint="lleg_joint_1" class="hip_yaw_l"/>
    <position name="lleg_joint_2" joint="lleg_joint_2" class="hip_roll_l"/>
    <position name="lleg_joint_3" joint="lleg_joint_3" class="hip_pitch"/>
    <position name="lleg_joint_4" joint="lleg_joint_4" class="knee"/>
    <position name="lleg_joint_5" joint="lleg_joint_5" class="ankle_pitch"/>
    <position name="lleg_joint_6" joint="lleg_joint_6" class="ankle_roll"/>
    <position name="rleg_joint_1" joint="rleg_joint_1" class="hip_yaw_r"/>
    <position name="rleg_joint_2" joint="rleg_joint_2" class="hip_roll_r"/>
    <position name="rleg_joint_3" joint="rleg_joint_3" class="hip_pitch"/>
    <position name="rleg_joint_4" joint="rleg_joint_4" class="knee"/>
    <position name="rleg_joint_5" joint="rleg_joint_5" class="ankle_pitch"/>
    <position name="rleg_joint_6" joint="rleg_joint_6" class="ankle_roll"/>
    <position name="larm_joint_1" joint="larm_joint_1" class="shoulder_pitch"/>
    <position name="larm_joint_2" joint="larm_joint_2" class="shoulder_roll_l"/>
    <position name="larm_joint_3" joint="larm_joint_3" class="arm_yaw"/>
    <position name="larm_joint_4" joint="larm_joint_4" class="elbow"/>
    <position name="larm_joint_5" joint="larm_joint_5" class="hand"/>
    <position name="rarm_joint_1" joint="rarm_joint_1" class="shoulder_pitch"/>
    <position name="rarm_joint_2" joint="rarm_joint_2" class="shoulder_roll_r"/>
    <position name="rarm_joint_3" joint="rarm_joint_3" class="arm_yaw"/>
    <position name="rarm_joint_4" joint="rarm_joint_4" class="elbow"/>
    <position name="rarm_joint_5" joint="rarm_joint_5" class="hand"/>
    <position name="head_joint_1" joint="head_joint_1" class="neck_pan"/>
    <position name="head_joint_2" joint="head_joint_2" class="neck_tilt"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <touch name="lfoot_touch" site="lfoot_touch_site"/>
    <touch name="rfoot_touch" site="rfoot_touch_site"/>
    <jointpos name="pos_body_joint_1" joint="body_joint_1"/>
    <jointpos name="pos_lleg_joint_1" joint="lleg_joint_1"/>
    <jointpos name="pos_lleg_joint_2" joint="lleg_joint_2"/>
    <jointpos name="pos_lleg_joint_3" joint="lleg_joint_3"/>
    <jointpos name="pos_lleg_joint_4" joint="lleg_joint_4"/>
    <jointpos name="pos_lleg_joint_5" joint="lleg_joint_5"/>
    <jointpos name="pos_lleg_joint_6" joint="lleg_joint_6"/>
    <jointpos name="pos_rleg_joint_1" joint="rleg_joint_1"/>
    <jointpos name="pos_rleg_joint_2" joint="rleg_joint_2"/>
    <jointpos name="pos_rleg_joint_3" joint="rleg_joint_3"/>
    <jointpos name="pos_rleg_joint_4" joint="rleg_joint_4"/>
    <jointpos name="pos_rleg_joint_5" joint="rleg_joint_5"/>
    <jointpos name="pos_rleg_joint_6" joint="rleg_joint_6"/>
    <jointpos name="pos_larm_joint_1" joint="larm_joint_1"/>
    <jointpos name="pos_larm_joint_2" joint="larm_joint_2"/>
    <jointpos name="pos_larm_joint_3" joint="larm_joint_3"/>
    <jointpos name="pos_larm_joint_4" joint="larm_joint_4"/>
    <jointpos name="pos_larm_joint_5" joint="larm_joint_5"/>
    <jointpos name="pos_rarm_joint_1" joint="rarm_joint_1"/>
    <jointpos name="pos_rarm_joint_2" joint="rarm_joint_2"/>
    <jointpos name="pos_rarm_joint_3" joint="rarm_joint_3"/>
    <jointpos name="pos_rarm_joint_4" joint="rarm_joint_4"/>
    <jointpos name="pos_rarm_joint_5" joint="rarm_joint_5"/>
    <jointpos name="pos_head_joint_1" joint="head_joint_1"/>
    <jointpos name="pos_head_joint_2" joint="head_joint_2"/>
  </sensor>

  <keyframe>
    <!-- qpos in MuJoCo's tree order: root (x y z qw qx qy qz), body_joint_1, head_joint_1..2,
         larm_joint_1..5, rarm_joint_1..5, lleg_joint_1 3 2 4 5 6, rleg_joint_1 3 2 4 5 6.
         Base height 0.055 + 2 * 0.100 * cos(0.35) + 0.035 = 0.277875 puts the soles on the floor.
         ctrl in actuator (canonical) order. -->
    <key name="home"
         qpos="0 0 0.277875 1 0 0 0
               0  0 0
               0 0.1 0 -0.3 0  0 -0.1 0 -0.3 0
               0 -0.35 0 0.7 -0.35 0  0 -0.35 0 0.7 -0.35 0"
         ctrl="0  0 0 -0.35 0.7 -0.35 0  0 0 -0.35 0.7 -0.35 0
               0 0.1 0 -0.3 0  0 -0.1 0 -0.3 0  0 0"/>
  </keyframe>
</mujoco>
