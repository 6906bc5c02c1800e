<?xml version="1.0"?>
<!-- The Bioloid humanoid, Type A: its 18 AX-12A joints and the limits bica clamps every goal
     to. A joint's servo ID follows from its name by the ROBOTIS ID map: 1/2 shoulder pitch R/L,
     3/4 shoulder roll, 5/6 elbow, 7/8 hip yaw, 9/10 hip roll, 11/12 hip pitch, 13/14 knee,
     15/16 ankle pitch, 17/18 ankle roll (odd = right).

     Angles are the servo's own, by the convention of ROBOTIS's motion file: 0 is the middle of
     the range (raw position 511.5), 300/1023 = 0.293 degrees per raw step, positive
     counter-clockwise (the direction positions grow), at most +-150 degrees (2.618 rad, raw
     0-1023, the AX-12A's 300 degrees). The left servos are mounted mirror-wise: a pose and its
     mirror image put a left/right pair at positions summing to 1023, so the left limits are the
     right ones mirrored about 511.5.

     Where the limits come from (no robot was at hand to measure its frame's stops): the range
     ROBOTIS's own Type A motion file (bio_prm_humanoidtypea_en.mtn, beside this file; 255 pages,
     every pose the robot is sold to reach, get-ups included) gives each pair of joints, the
     right joint's positions joined with its left partner's mirrored (1023 - x), widened by 17
     raw steps (5 degrees) on each side, and cut at the servo's end where that is nearer. The
     frame's mechanical stops are not measured here: the file's poses are what the real robot
     is known to reach without meeting them (its get-ups fold the knees to raw 8 / 1015, near
     the servo's end), so a limit lies at most 5 degrees past such a pose, and no pose of the
     file is clipped (tested in bica-motor). The hip yaw's range is off centre: its servo is mounted turned (see Geometry below), the stance puts it at
     (raw 358 / 666, -46 degrees), and 512 is outside it. Each joint's comment gives the raw
     limits, the file's extreme they come from and their angles. A robot built differently
     brings its own description (bica's urdf option).

     Geometry (for the simulator, hw/world's body module). Every link's frame has its origin on
     the joint that carries it and is aligned with the torso's (x forward, y left, z up) when the
     servos stand at 511.5, except below the hip yaw, whose frames are aligned in the stance
     (raw 358 / 666): the hip yaw servo is mounted turned by 45 degrees, so its joint origin turns
     by the stance's angle and the feet point ahead there. At 511.5 the legs hang straight and the
     arms point sideways (shoulder roll axis vertical). A joint's angle is its servo's angle, and
     its axis says which way that turns the child: raw increasing turns it about +axis (right
     hand). The signs follow from the official poses: the knee only bends with raw decreasing
     (its range), hip and ankle pitch then follow from "Sit down" keeping the torso's lean (hip
     and ankle changes summing to the knee's), hip and ankle roll cancel in the stance (feet
     parallel to the torso), and "Walk Ready" hangs the arms down only with the shoulder pitch
     and roll axes below.
     Facts: link offsets and collision boxes from the public robkwan/bioloid_ros2
     bioloid_description/urdf/typea.urdf (metres), re-expressed in these frames; that file's
     hip twist origin also gives the 45-degree mount. Its masses (10 kg in all) and inertias (up
     to 0.98 kg m^2) are far from a 1.7 kg robot, so masses are bica's own: an AX-12A weighs
     54.6 g (datasheet), frames and brackets 12-40 g, the torso 0.44 kg with its 4 servos, the
     CM-5 controller and battery: 1.66 kg in all, ROBOTIS's Type A being about 1.7 kg. The
     Kinect bar (0.28 x 0.065 x 0.04 m, in the torso link) is taken as 0.40 kg: the sensor
     without its stand and tilt base, an assumption (the real setup's was not weighed); the
     knees then carry about 0.5 N m in the stance, a third of the AX-12A's 1.5. Inertias are
     those of the collision boxes filled uniformly with each link's mass (computed, not measured). -->
<robot name="bioloid_type_a">
  <link name="torso">
    <!-- servos 1, 2, 7, 8, the controller and battery (0.44 kg); the Kinect bar on the head, without its stand (0.40 kg, assumed) -->
    <inertial>
      <origin xyz="-0.013516 0 0.023356"/>
      <mass value="0.8400"/>
      <inertia ixx="5.6959e-03" ixy="0.0000e+00" ixz="-4.2951e-06" iyy="3.1296e-03" iyz="0.0000e+00" izz="3.3632e-03"/>
    </inertial>
    <visual name="chest"><origin xyz="-0.019 0 -0.015"/><geometry><box size="0.0905 0.103 0.0635"/></geometry><material name="torso_chest"><color rgba="0.16 0.16 0.18 1"/></material></visual>
    <visual name="belly"><origin xyz="-0.00625 0 -0.0648"/><geometry><box size="0.065 0.099 0.043"/></geometry><material name="torso_belly"><color rgba="0.16 0.16 0.18 1"/></material></visual>
    <visual name="head"><origin xyz="-0.0122 0 0.035"/><geometry><box size="0.054 0.033 0.044"/></geometry><material name="torso_head"><color rgba="0.16 0.16 0.18 1"/></material></visual>
    <visual name="kinect"><origin xyz="-0.0122 0 0.077"/><geometry><box size="0.065 0.28 0.04"/></geometry><material name="torso_kinect"><color rgba="0.04 0.04 0.045 1"/></material></visual>
    <collision name="chest"><origin xyz="-0.019 0 -0.015"/><geometry><box size="0.0905 0.103 0.0635"/></geometry></collision>
    <collision name="belly"><origin xyz="-0.00625 0 -0.0648"/><geometry><box size="0.065 0.099 0.043"/></geometry></collision>
    <collision name="head"><origin xyz="-0.0122 0 0.035"/><geometry><box size="0.054 0.033 0.044"/></geometry></collision>
    <collision name="kinect"><origin xyz="-0.0122 0 0.077"/><geometry><box size="0.065 0.28 0.04"/></geometry></collision>
  </link>
  <link name="r_shoulder">
    <inertial>
      <origin xyz="0.006 -0.0375 0"/>
      <mass value="0.0120"/>
      <inertia ixx="4.0000e-06" ixy="0.0000e+00" ixz="0.0000e+00" iyy="4.2250e-06" iyz="0.0000e+00" izz="2.8170e-06"/>
    </inertial>
    <visual name="bracket"><origin xyz="0.006 -0.0375 0"/><geometry><box size="0.039 0.036 0.052"/></geometry><material name="r_shoulder_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="bracket"><origin xyz="0.006 -0.0375 0"/><geometry><box size="0.039 0.036 0.052"/></geometry></collision>
  </link>
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0 -0.035437 0"/>
      <mass value="0.0700"/>
      <inertia ixx="5.7467e-05" ixy="0.0000e+00" ixz="0.0000e+00" iyy="1.9917e-05" iyz="0.0000e+00" izz="5.0254e-05"/>
    </inertial>
    <visual name="servo"><origin xyz="0 -0.0148 0"/><geometry><box size="0.033 0.054 0.044"/></geometry><material name="r_upper_arm_servo"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <visual name="bracket"><origin xyz="0 -0.0555 0"/><geometry><box size="0.033 0.047 0.052"/></geometry><material name="r_upper_arm_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="servo"><origin xyz="0 -0.0148 0"/><geometry><box size="0.033 0.054 0.044"/></geometry></collision>
    <collision name="bracket"><origin xyz="0 -0.0555 0"/><geometry><box size="0.033 0.047 0.052"/></geometry></collision>
  </link>
  <link name="r_forearm">
    <inertial>
      <origin xyz="-0.002013 -0.033377 0"/>
      <mass value="0.0800"/>
      <inertia ixx="7.3487e-05" ixy="-5.9142e-06" ixz="0.0000e+00" iyy="1.8187e-05" iyz="0.0000e+00" izz="6.8339e-05"/>
    </inertial>
    <visual name="servo"><origin xyz="0 -0.017 0"/><geometry><box size="0.033 0.058 0.044"/></geometry><material name="r_forearm_servo"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <visual name="palm"><origin xyz="0 -0.039 0"/><geometry><box size="0.0265 0.0131 0.044"/></geometry><material name="r_forearm_palm"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <visual name="fingers"><origin xyz="-0.0077 -0.0701 0"/><geometry><box size="0.0175 0.0575 0.035"/></geometry><material name="r_forearm_fingers"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="servo"><origin xyz="0 -0.017 0"/><geometry><box size="0.033 0.058 0.044"/></geometry></collision>
    <collision name="palm"><origin xyz="0 -0.039 0"/><geometry><box size="0.0265 0.0131 0.044"/></geometry></collision>
    <collision name="fingers"><origin xyz="-0.0077 -0.0701 0"/><geometry><box size="0.0175 0.0575 0.035"/></geometry></collision>
  </link>
  <link name="r_hip">
    <inertial>
      <origin xyz="-0.02 -0.0008 -0.041"/>
      <mass value="0.0200"/>
      <inertia ixx="4.1354e-06" ixy="0.0000e+00" ixz="0.0000e+00" iyy="1.4215e-05" iyz="0.0000e+00" izz="1.2883e-05"/>
    </inertial>
    <visual name="bracket"><origin xyz="-0.02 -0.0008 -0.041"/><geometry><box size="0.083 0.029 0.0405"/></geometry><material name="r_hip_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="bracket"><origin xyz="-0.02 -0.0008 -0.041"/><geometry><box size="0.083 0.029 0.0405"/></geometry></collision>
  </link>
  <link name="r_pelvis">
    <inertial>
      <origin xyz="-0.02 0 -0.0135"/>
      <mass value="0.1400"/>
      <inertia ixx="4.9012e-05" ixy="0.0000e+00" ixz="0.0000e+00" iyy="9.0993e-05" iyz="0.0000e+00" izz="7.9315e-05"/>
    </inertial>
    <visual name="servos"><origin xyz="-0.02 0 -0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry><material name="r_pelvis_servos"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <collision name="servos"><origin xyz="-0.02 0 -0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry></collision>
  </link>
  <link name="r_thigh">
    <inertial>
      <origin xyz="-0.002809 0 -0.041322"/>
      <mass value="0.0300"/>
      <inertia ixx="2.9375e-05" ixy="0.0000e+00" ixz="-2.2060e-06" iyy="2.6448e-05" iyz="0.0000e+00" izz="9.0782e-06"/>
    </inertial>
    <visual name="upper"><origin xyz="0 0 -0.0214"/><geometry><box size="0.03 0.049 0.065"/></geometry><material name="r_thigh_upper"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <visual name="lower"><origin xyz="-0.0065 0 -0.0675"/><geometry><box size="0.0371 0.049 0.04"/></geometry><material name="r_thigh_lower"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="upper"><origin xyz="0 0 -0.0214"/><geometry><box size="0.03 0.049 0.065"/></geometry></collision>
    <collision name="lower"><origin xyz="-0.0065 0 -0.0675"/><geometry><box size="0.0371 0.049 0.04"/></geometry></collision>
  </link>
  <link name="r_shin">
    <inertial>
      <origin xyz="0.014071 0 -0.028084"/>
      <mass value="0.0800"/>
      <inertia ixx="8.2316e-05" ixy="0.0000e+00" ixz="9.6426e-07" iyy="7.8527e-05" iyz="0.0000e+00" izz="2.5563e-05"/>
    </inertial>
    <visual name="servo"><origin xyz="0.0135 0 0"/><geometry><box size="0.051 0.044 0.033"/></geometry><material name="r_shin_servo"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <visual name="frame"><origin xyz="0.0145 0 -0.0492"/><geometry><box size="0.03 0.049 0.067"/></geometry><material name="r_shin_frame"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="servo"><origin xyz="0.0135 0 0"/><geometry><box size="0.051 0.044 0.033"/></geometry></collision>
    <collision name="frame"><origin xyz="0.0145 0 -0.0492"/><geometry><box size="0.03 0.049 0.067"/></geometry></collision>
  </link>
  <link name="r_ankle">
    <inertial>
      <origin xyz="-0.0167 0 0.0135"/>
      <mass value="0.1400"/>
      <inertia ixx="4.9012e-05" ixy="0.0000e+00" ixz="0.0000e+00" iyy="9.0993e-05" iyz="0.0000e+00" izz="7.9315e-05"/>
    </inertial>
    <visual name="servos"><origin xyz="-0.0167 0 0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry><material name="r_ankle_servos"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <collision name="servos"><origin xyz="-0.0167 0 0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry></collision>
  </link>
  <link name="r_foot">
    <inertial>
      <origin xyz="-0.010199 0 -0.01578"/>
      <mass value="0.0400"/>
      <inertia ixx="1.3100e-05" ixy="0.0000e+00" ixz="2.7660e-06" iyy="3.6148e-05" iyz="0.0000e+00" izz="3.5617e-05"/>
    </inertial>
    <visual name="bracket"><origin xyz="-0.016 0 -0.009"/><geometry><box size="0.083 0.029 0.0405"/></geometry><material name="r_foot_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <visual name="sole"><origin xyz="0 0 -0.0277"/><geometry><box size="0.101 0.061 0.009"/></geometry><material name="r_foot_sole"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="bracket"><origin xyz="-0.016 0 -0.009"/><geometry><box size="0.083 0.029 0.0405"/></geometry></collision>
    <collision name="sole"><origin xyz="0 0 -0.0277"/><geometry><box size="0.101 0.061 0.009"/></geometry></collision>
  </link>
  <link name="l_shoulder">
    <inertial>
      <origin xyz="0.006 0.0375 0"/>
      <mass value="0.0120"/>
      <inertia ixx="4.0000e-06" ixy="0.0000e+00" ixz="0.0000e+00" iyy="4.2250e-06" iyz="0.0000e+00" izz="2.8170e-06"/>
    </inertial>
    <visual name="bracket"><origin xyz="0.006 0.0375 0"/><geometry><box size="0.039 0.036 0.052"/></geometry><material name="l_shoulder_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="bracket"><origin xyz="0.006 0.0375 0"/><geometry><box size="0.039 0.036 0.052"/></geometry></collision>
  </link>
  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0 0.035437 0"/>
      <mass value="0.0700"/>
      <inertia ixx="5.7467e-05" ixy="0.0000e+00" ixz="0.0000e+00" iyy="1.9917e-05" iyz="0.0000e+00" izz="5.0254e-05"/>
    </inertial>
    <visual name="servo"><origin xyz="0 0.0148 0"/><geometry><box size="0.033 0.054 0.044"/></geometry><material name="l_upper_arm_servo"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <visual name="bracket"><origin xyz="0 0.0555 0"/><geometry><box size="0.033 0.047 0.052"/></geometry><material name="l_upper_arm_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="servo"><origin xyz="0 0.0148 0"/><geometry><box size="0.033 0.054 0.044"/></geometry></collision>
    <collision name="bracket"><origin xyz="0 0.0555 0"/><geometry><box size="0.033 0.047 0.052"/></geometry></collision>
  </link>
  <link name="l_forearm">
    <inertial>
      <origin xyz="-0.002013 0.033377 0"/>
      <mass value="0.0800"/>
      <inertia ixx="7.3487e-05" ixy="5.9142e-06" ixz="0.0000e+00" iyy="1.8187e-05" iyz="0.0000e+00" izz="6.8339e-05"/>
    </inertial>
    <visual name="servo"><origin xyz="0 0.017 0"/><geometry><box size="0.033 0.058 0.044"/></geometry><material name="l_forearm_servo"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <visual name="palm"><origin xyz="0 0.039 0"/><geometry><box size="0.0265 0.0131 0.044"/></geometry><material name="l_forearm_palm"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <visual name="fingers"><origin xyz="-0.0077 0.0701 0"/><geometry><box size="0.0175 0.0575 0.035"/></geometry><material name="l_forearm_fingers"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="servo"><origin xyz="0 0.017 0"/><geometry><box size="0.033 0.058 0.044"/></geometry></collision>
    <collision name="palm"><origin xyz="0 0.039 0"/><geometry><box size="0.0265 0.0131 0.044"/></geometry></collision>
    <collision name="fingers"><origin xyz="-0.0077 0.0701 0"/><geometry><box size="0.0175 0.0575 0.035"/></geometry></collision>
  </link>
  <link name="l_hip">
    <inertial>
      <origin xyz="-0.02 0.0008 -0.041"/>
      <mass value="0.0200"/>
      <inertia ixx="4.1354e-06" ixy="0.0000e+00" ixz="0.0000e+00" iyy="1.4215e-05" iyz="0.0000e+00" izz="1.2883e-05"/>
    </inertial>
    <visual name="bracket"><origin xyz="-0.02 0.0008 -0.041"/><geometry><box size="0.083 0.029 0.0405"/></geometry><material name="l_hip_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="bracket"><origin xyz="-0.02 0.0008 -0.041"/><geometry><box size="0.083 0.029 0.0405"/></geometry></collision>
  </link>
  <link name="l_pelvis">
    <inertial>
      <origin xyz="-0.02 0 -0.0135"/>
      <mass value="0.1400"/>
      <inertia ixx="4.9012e-05" ixy="0.0000e+00" ixz="0.0000e+00" iyy="9.0993e-05" iyz="0.0000e+00" izz="7.9315e-05"/>
    </inertial>
    <visual name="servos"><origin xyz="-0.02 0 -0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry><material name="l_pelvis_servos"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <collision name="servos"><origin xyz="-0.02 0 -0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry></collision>
  </link>
  <link name="l_thigh">
    <inertial>
      <origin xyz="-0.002809 0 -0.041322"/>
      <mass value="0.0300"/>
      <inertia ixx="2.9375e-05" ixy="0.0000e+00" ixz="-2.2060e-06" iyy="2.6448e-05" iyz="0.0000e+00" izz="9.0782e-06"/>
    </inertial>
    <visual name="upper"><origin xyz="0 0 -0.0214"/><geometry><box size="0.03 0.049 0.065"/></geometry><material name="l_thigh_upper"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <visual name="lower"><origin xyz="-0.0065 0 -0.0675"/><geometry><box size="0.0371 0.049 0.04"/></geometry><material name="l_thigh_lower"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="upper"><origin xyz="0 0 -0.0214"/><geometry><box size="0.03 0.049 0.065"/></geometry></collision>
    <collision name="lower"><origin xyz="-0.0065 0 -0.0675"/><geometry><box size="0.0371 0.049 0.04"/></geometry></collision>
  </link>
  <link name="l_shin">
    <inertial>
      <origin xyz="0.014071 0 -0.028084"/>
      <mass value="0.0800"/>
      <inertia ixx="8.2316e-05" ixy="0.0000e+00" ixz="9.6426e-07" iyy="7.8527e-05" iyz="0.0000e+00" izz="2.5563e-05"/>
    </inertial>
    <visual name="servo"><origin xyz="0.0135 0 0"/><geometry><box size="0.051 0.044 0.033"/></geometry><material name="l_shin_servo"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <visual name="frame"><origin xyz="0.0145 0 -0.0492"/><geometry><box size="0.03 0.049 0.067"/></geometry><material name="l_shin_frame"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="servo"><origin xyz="0.0135 0 0"/><geometry><box size="0.051 0.044 0.033"/></geometry></collision>
    <collision name="frame"><origin xyz="0.0145 0 -0.0492"/><geometry><box size="0.03 0.049 0.067"/></geometry></collision>
  </link>
  <link name="l_ankle">
    <inertial>
      <origin xyz="-0.0167 0 0.0135"/>
      <mass value="0.1400"/>
      <inertia ixx="4.9012e-05" ixy="0.0000e+00" ixz="0.0000e+00" iyy="9.0993e-05" iyz="0.0000e+00" izz="7.9315e-05"/>
    </inertial>
    <visual name="servos"><origin xyz="-0.0167 0 0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry><material name="l_ankle_servos"><color rgba="0.1 0.1 0.11 1"/></material></visual>
    <collision name="servos"><origin xyz="-0.0167 0 0.0135"/><geometry><box size="0.0721 0.04 0.051"/></geometry></collision>
  </link>
  <link name="l_foot">
    <inertial>
      <origin xyz="-0.010199 0 -0.01578"/>
      <mass value="0.0400"/>
      <inertia ixx="1.3100e-05" ixy="0.0000e+00" ixz="2.7660e-06" iyy="3.6148e-05" iyz="0.0000e+00" izz="3.5617e-05"/>
    </inertial>
    <visual name="bracket"><origin xyz="-0.016 0 -0.009"/><geometry><box size="0.083 0.029 0.0405"/></geometry><material name="l_foot_bracket"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <visual name="sole"><origin xyz="0 0 -0.0277"/><geometry><box size="0.101 0.061 0.009"/></geometry><material name="l_foot_sole"><color rgba="0.62 0.63 0.66 1"/></material></visual>
    <collision name="bracket"><origin xyz="-0.016 0 -0.009"/><geometry><box size="0.083 0.029 0.0405"/></geometry></collision>
    <collision name="sole"><origin xyz="0 0 -0.0277"/><geometry><box size="0.101 0.061 0.009"/></geometry></collision>
  </link>
  <joint name="r_shoulder_pitch" type="revolute">  <!-- servo ID 1 -->
    <parent link="torso"/>
    <child link="r_shoulder"/>
    <origin xyz="0 -0.032 0"/>
    <axis xyz="0 -1 0"/>
    <!-- raw 149 = the file's 166 - 17 .. 850 = the file's 833 + 17: -106.3 .. 99.3 deg -->
    <limit lower="-1.855373" upper="1.732534" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_shoulder_pitch" type="revolute">  <!-- servo ID 2 -->
    <parent link="torso"/>
    <child link="l_shoulder"/>
    <origin xyz="0 0.032 0"/>
    <axis xyz="0 1 0"/>
    <!-- raw 173 = the file's 190 - 17 .. 874 = the file's 857 + 17: -99.3 .. 106.3 deg -->
    <limit lower="-1.732534" upper="1.855373" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_shoulder_roll" type="revolute">  <!-- servo ID 3 -->
    <parent link="r_shoulder"/>
    <child link="r_upper_arm"/>
    <origin xyz="0.014 -0.044 0"/>
    <axis xyz="0 0 -1"/>
    <!-- raw 108 = the file's 125 - 17 .. 787 = the file's 770 + 17: -118.3 .. 80.8 deg -->
    <limit lower="-2.065221" upper="1.410083" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_shoulder_roll" type="revolute">  <!-- servo ID 4 -->
    <parent link="l_shoulder"/>
    <child link="l_upper_arm"/>
    <origin xyz="0.014 0.044 0"/>
    <axis xyz="0 0 -1"/>
    <!-- raw 236 = the file's 253 - 17 .. 915 = the file's 898 + 17: -80.8 .. 118.3 deg -->
    <limit lower="-1.410083" upper="2.065221" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_elbow" type="revolute">  <!-- servo ID 5 -->
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 -0.0675 0"/>
    <axis xyz="0 0 -1"/>
    <!-- raw 138 = the file's 155 - 17 .. 554 = the file's 537 + 17: -109.5 .. 12.5 deg -->
    <limit lower="-1.911673" upper="0.217527" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_elbow" type="revolute">  <!-- servo ID 6 -->
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0 0.0675 0"/>
    <axis xyz="0 0 -1"/>
    <!-- raw 469 = the file's 486 - 17 .. 885 = the file's 868 + 17: -12.5 .. 109.5 deg -->
    <limit lower="-0.217527" upper="1.911673" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_hip_yaw" type="revolute">  <!-- servo ID 7 -->
    <parent link="torso"/>
    <child link="r_hip"/>
    <origin xyz="0 -0.0385 -0.0655" rpy="0 0 -0.785654"/>
    <axis xyz="0 0 -1"/>
    <!-- raw 263 = the file's 280 - 17 .. 438 = the file's 421 + 17: -72.9 .. -21.6 deg -->
    <limit lower="-1.271890" upper="-0.376192" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_hip_yaw" type="revolute">  <!-- servo ID 8 -->
    <parent link="torso"/>
    <child link="l_hip"/>
    <origin xyz="0 0.0385 -0.0655" rpy="0 0 0.785654"/>
    <axis xyz="0 0 -1"/>
    <!-- raw 585 = the file's 602 - 17 .. 760 = the file's 743 + 17: 21.6 .. 72.9 deg -->
    <limit lower="0.376192" upper="1.271890" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_hip_roll" type="revolute">  <!-- servo ID 9 -->
    <parent link="r_hip"/>
    <child link="r_pelvis"/>
    <origin xyz="0 0 -0.05"/>
    <axis xyz="1 0 0"/>
    <!-- raw 231 = the file's 248 - 17 .. 558 = the file's 541 + 17: -82.3 .. 13.6 deg -->
    <limit lower="-1.435675" upper="0.238000" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_hip_roll" type="revolute">  <!-- servo ID 10 -->
    <parent link="l_hip"/>
    <child link="l_pelvis"/>
    <origin xyz="0 0 -0.05"/>
    <axis xyz="1 0 0"/>
    <!-- raw 465 = the file's 482 - 17 .. 792 = the file's 775 + 17: -13.6 .. 82.3 deg -->
    <limit lower="-0.238000" upper="1.435675" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_hip_pitch" type="revolute">  <!-- servo ID 11 -->
    <parent link="r_pelvis"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- raw 32 = the file's 49 - 17 .. 628 = the file's 611 + 17: -140.6 .. 34.2 deg -->
    <limit lower="-2.454210" upper="0.596279" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_hip_pitch" type="revolute">  <!-- servo ID 12 -->
    <parent link="l_pelvis"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- raw 395 = the file's 412 - 17 .. 991 = the file's 974 + 17: -34.2 .. 140.6 deg -->
    <limit lower="-0.596279" upper="2.454210" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_knee" type="revolute">  <!-- servo ID 13 -->
    <parent link="r_thigh"/>
    <child link="r_shin"/>
    <origin xyz="-0.0145 0 -0.075"/>
    <axis xyz="0 -1 0"/>
    <!-- raw 0 (the servo's end; the file's 8) .. 541 = the file's 524 + 17: -150.0 .. 8.7 deg -->
    <limit lower="-2.617994" upper="0.150989" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_knee" type="revolute">  <!-- servo ID 14 -->
    <parent link="l_thigh"/>
    <child link="l_shin"/>
    <origin xyz="-0.0145 0 -0.075"/>
    <axis xyz="0 1 0"/>
    <!-- raw 482 = the file's 499 - 17 .. 1023 (the servo's end; the file's 1015): -8.7 .. 150.0 deg -->
    <limit lower="-0.150989" upper="2.617994" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_ankle_pitch" type="revolute">  <!-- servo ID 15 -->
    <parent link="r_shin"/>
    <child link="r_ankle"/>
    <origin xyz="0.0145 0 -0.071"/>
    <axis xyz="0 -1 0"/>
    <!-- raw 405 = the file's 422 - 17 .. 867 = the file's 850 + 17: -31.2 .. 104.3 deg -->
    <limit lower="-0.545096" upper="1.819545" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_ankle_pitch" type="revolute">  <!-- servo ID 16 -->
    <parent link="l_shin"/>
    <child link="l_ankle"/>
    <origin xyz="0.0145 0 -0.071"/>
    <axis xyz="0 1 0"/>
    <!-- raw 156 = the file's 173 - 17 .. 618 = the file's 601 + 17: -104.3 .. 31.2 deg -->
    <limit lower="-1.819545" upper="0.545096" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_ankle_roll" type="revolute">  <!-- servo ID 17 -->
    <parent link="r_ankle"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <!-- raw 277 = the file's 294 - 17 .. 596 = the file's 579 + 17: -68.8 .. 24.8 deg -->
    <limit lower="-1.200234" upper="0.432494" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_ankle_roll" type="revolute">  <!-- servo ID 18 -->
    <parent link="l_ankle"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <!-- raw 427 = the file's 444 - 17 .. 746 = the file's 729 + 17: -24.8 .. 68.8 deg -->
    <limit lower="-0.432494" upper="1.200234" effort="1.5" velocity="6.18"/>
  </joint>
</robot>
