<?xml version="1.0"?>
<!-- The Bioloid humanoid, Type A: its 18 AX-12A joints and the limits bica clamps every goal
     to. A joint's servo ID follows from its name by the ROBOTIS ID map: 1/2 shoulder pitch R/L,
     3/4 shoulder roll, 5/6 elbow, 7/8 hip yaw, 9/10 hip roll, 11/12 hip pitch, 13/14 knee,
     15/16 ankle pitch, 17/18 ankle roll (odd = right).

     Angles are the servo's own: 0 is the middle of its range (raw position 511.5), positive
     counter-clockwise, at most +-150 degrees (2.618 rad). The limits here are a cautious first
     cut, narrower than the servo's range where a limb would hit the body or another limb;
     they are not measured on a robot: check them on yours and narrow them further where your
     build needs it. The kinematic tree carries no geometry yet (the simulator adds it). -->
<robot name="bioloid_type_a">
  <link name="torso"/>
  <link name="r_shoulder"/>
  <link name="l_shoulder"/>
  <link name="r_upper_arm"/>
  <link name="l_upper_arm"/>
  <link name="r_forearm"/>
  <link name="l_forearm"/>
  <link name="r_hip"/>
  <link name="l_hip"/>
  <link name="r_pelvis"/>
  <link name="l_pelvis"/>
  <link name="r_thigh"/>
  <link name="l_thigh"/>
  <link name="r_shin"/>
  <link name="l_shin"/>
  <link name="r_ankle"/>
  <link name="l_ankle"/>
  <link name="r_foot"/>
  <link name="l_foot"/>
  <joint name="r_shoulder_pitch" type="revolute">  <!-- servo ID 1 -->
    <parent link="torso"/>
    <child link="r_shoulder"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_shoulder_pitch" type="revolute">  <!-- servo ID 2 -->
    <parent link="torso"/>
    <child link="l_shoulder"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_shoulder_roll" type="revolute">  <!-- servo ID 3 -->
    <parent link="r_shoulder"/>
    <child link="r_upper_arm"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6" upper="1.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_shoulder_roll" type="revolute">  <!-- servo ID 4 -->
    <parent link="l_shoulder"/>
    <child link="l_upper_arm"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6" upper="1.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_elbow" type="revolute">  <!-- servo ID 5 -->
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_elbow" type="revolute">  <!-- servo ID 6 -->
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_hip_yaw" type="revolute">  <!-- servo ID 7 -->
    <parent link="torso"/>
    <child link="r_hip"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.8" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_hip_yaw" type="revolute">  <!-- servo ID 8 -->
    <parent link="torso"/>
    <child link="l_hip"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.8" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_hip_roll" type="revolute">  <!-- servo ID 9 -->
    <parent link="r_hip"/>
    <child link="r_pelvis"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_hip_roll" type="revolute">  <!-- servo ID 10 -->
    <parent link="l_hip"/>
    <child link="l_pelvis"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_hip_pitch" type="revolute">  <!-- servo ID 11 -->
    <parent link="r_pelvis"/>
    <child link="r_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_hip_pitch" type="revolute">  <!-- servo ID 12 -->
    <parent link="l_pelvis"/>
    <child link="l_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_knee" type="revolute">  <!-- servo ID 13 -->
    <parent link="r_thigh"/>
    <child link="r_shin"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_knee" type="revolute">  <!-- servo ID 14 -->
    <parent link="l_thigh"/>
    <child link="l_shin"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_ankle_pitch" type="revolute">  <!-- servo ID 15 -->
    <parent link="r_shin"/>
    <child link="r_ankle"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_ankle_pitch" type="revolute">  <!-- servo ID 16 -->
    <parent link="l_shin"/>
    <child link="l_ankle"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="r_ankle_roll" type="revolute">  <!-- servo ID 17 -->
    <parent link="r_ankle"/>
    <child link="r_foot"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.5" velocity="6.18"/>
  </joint>
  <joint name="l_ankle_roll" type="revolute">  <!-- servo ID 18 -->
    <parent link="l_ankle"/>
    <child link="l_foot"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.5" velocity="6.18"/>
  </joint>
</robot>
