<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820 - APPROXIMATE, self-contained model for sv_planning.

  * Kinematics follow the public iiwa14 R820 data (KUKA datasheet; the same
    joint origins, axes and limits as the ROS iiwa_stack "iiwa14.xacro" and
    Drake's "iiwa14" URDF descriptions): joint offsets 0.1575 (base to A1),
    0.2025, 0.2045, 0.2155, 0.1845, 0.2155, 0.081 m, and the flange
    (iiwa_link_ee) 0.045 m after A7, i.e. 1.306 m above the base at q = 0.
    Position limits +-170, +-120, +-170, +-120, +-170, +-120, +-175 deg.
    Effort / velocity limits are the datasheet values (320, 320, 176, 176,
    110, 40, 40 Nm; 85, 85, 100, 75, 130, 135, 135 deg/s).
  * Collision geometry is NOT the manufacturer's meshes: it is hand-fitted
    primitives (cylinders about the joint axes plus one slanted cylinder per
    bent link, a box for the base's connector housing) chosen to ENVELOPE each
    link with about 3 mm margin (the base's mounting face z = 0 excepted: the
    base primitives end exactly on it). Adjacent links' primitives overlap
    at the joints.
    Visual geometry is identical to the collision geometry.
  * Inertial data are plausible approximations (link masses close to the
    public values; COM and diagonal inertia of a uniform solid of the link's
    shape), not manufacturer data. Do not use for precise dynamics.
  No mesh files are referenced; nothing is loaded at run time.
-->
<robot name="iiwa14">
  <material name="iiwa_grey"><color rgba="0.4 0.4 0.4 1.0"/></material>
  <material name="iiwa_orange"><color rgba="1.0 0.4235 0.0392 1.0"/></material>
  <link name="iiwa_link_0">
    <inertial>
      <origin xyz="-0.013 0 0.0715" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0221" ixy="0" ixz="0" iyy="0.0282" iyz="0" izz="0.0306"/>
    </inertial>
    <!-- base plate: cylinder about z, r=0.126, z 0..0.036 -->
    <visual>
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.126" length="0.036"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.018" rpy="0 0 0"/>
      <geometry><cylinder radius="0.126" length="0.036"/></geometry>
    </collision>
    <!-- body: cylinder about z, r=0.118, z 0..0.161 (joint a1 at z=0.1575) -->
    <visual>
      <origin xyz="0 0 0.0805" rpy="0 0 0"/>
      <geometry><cylinder radius="0.118" length="0.161"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0805" rpy="0 0 0"/>
      <geometry><cylinder radius="0.118" length="0.161"/></geometry>
    </collision>
    <!-- rear connector housing (-x side): box x -0.140..-0.080, y +-0.075, z 0..0.157 -->
    <visual>
      <origin xyz="-0.11 0 0.0785" rpy="0 0 0"/>
      <geometry><box size="0.06 0.15 0.157"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.11 0 0.0785" rpy="0 0 0"/>
      <geometry><box size="0.06 0.15 0.157"/></geometry>
    </collision>
  </link>

  <joint name="joint_a1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="320" velocity="1.48352986419"/>
  </joint>
  <link name="iiwa_link_1">
    <inertial>
      <origin xyz="0 -0.0338 0.1224" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0321" ixy="0" ixz="0" iyy="0.0324" iyz="0" izz="0.012"/>
    </inertial>
    <!-- lower section: cylinder about the joint a1 axis (z), r=0.090, z -0.014..0.056 -->
    <visual>
      <origin xyz="0 0 0.021" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.07"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.021" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.07"/></geometry>
    </collision>
    <!-- slanted middle: cylinder from (0,-0.013,0.024) to (0,-0.048,0.161), r=0.081 -->
    <visual>
      <origin xyz="0 -0.0305 0.0925" rpy="0.250124415 0 0"/>
      <geometry><cylinder radius="0.081" length="0.1414"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0305 0.0925" rpy="0.250124415 0 0"/>
      <geometry><cylinder radius="0.081" length="0.1414"/></geometry>
    </collision>
    <!-- joint a2 housing: cylinder about the a2 axis (y, at z=0.2025), r=0.090, y -0.120..0.004 -->
    <visual>
      <origin xyz="0 -0.058 0.2025" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.09" length="0.124"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.058 0.2025" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.09" length="0.124"/></geometry>
    </collision>
  </link>

  <joint name="joint_a2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.57079632679 0 3.14159265359"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="320" velocity="1.48352986419"/>
  </joint>
  <link name="iiwa_link_2">
    <inertial>
      <origin xyz="0.0003 0.0588 0.042" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.031" ixy="0" ixz="0" iyy="0.0111" iyz="0" izz="0.0308"/>
    </inertial>
    <!-- joint a2 housing: cylinder about z (the a2 axis), r=0.092, z -0.015..0.136 -->
    <visual>
      <origin xyz="0 0 0.0605" rpy="0 0 0"/>
      <geometry><cylinder radius="0.092" length="0.151"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0605" rpy="0 0 0"/>
      <geometry><cylinder radius="0.092" length="0.151"/></geometry>
    </collision>
    <!-- slanted middle: cylinder from (0,0.012,0.060) to (0,0.166,-0.001), r=0.079 -->
    <visual>
      <origin xyz="0 0.089 0.0295" rpy="1.193653166 0 0"/>
      <geometry><cylinder radius="0.079" length="0.165641"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.089 0.0295" rpy="1.193653166 0 0"/>
      <geometry><cylinder radius="0.079" length="0.165641"/></geometry>
    </collision>
    <!-- joint a3 end: cylinder about y (the a3 axis), r=0.074, y 0.143..0.209 (joint a3 at y=0.2045) -->
    <visual>
      <origin xyz="0 0.176 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.074" length="0.066"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.176 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.074" length="0.066"/></geometry>
    </collision>
  </link>

  <joint name="joint_a3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.57079632679 0 3.14159265359"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="176" velocity="1.74532925199"/>
  </joint>
  <link name="iiwa_link_3">
    <inertial>
      <origin xyz="0 0.0296 0.1265" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0237" ixy="0" ixz="0" iyy="0.0225" iyz="0" izz="0.0072"/>
    </inertial>
    <!-- lower section: cylinder about the joint a3 axis (z), r=0.073, z -0.014..0.070 -->
    <visual>
      <origin xyz="0 0 0.028" rpy="0 0 0"/>
      <geometry><cylinder radius="0.073" length="0.084"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.028" rpy="0 0 0"/>
      <geometry><cylinder radius="0.073" length="0.084"/></geometry>
    </collision>
    <!-- slanted middle: cylinder from (0,-0.004,0.037) to (0,0.056,0.183), r=0.069 -->
    <visual>
      <origin xyz="0 0.026 0.11" rpy="-0.389917864 0 0"/>
      <geometry><cylinder radius="0.069" length="0.157848"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.026 0.11" rpy="-0.389917864 0 0"/>
      <geometry><cylinder radius="0.069" length="0.157848"/></geometry>
    </collision>
    <!-- joint a4 housing: cylinder about the a4 axis (y, at z=0.2155), r=0.073, y -0.005..0.119 -->
    <visual>
      <origin xyz="0 0.057 0.2155" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.073" length="0.124"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.057 0.2155" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.073" length="0.124"/></geometry>
    </collision>
  </link>

  <joint name="joint_a4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="176" velocity="1.30899693899"/>
  </joint>
  <link name="iiwa_link_4">
    <inertial>
      <origin xyz="0 0.0674 0.0343" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0169" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0162"/>
    </inertial>
    <!-- joint a4 housing: cylinder about z (the a4 axis), r=0.074, z -0.016..0.119 -->
    <visual>
      <origin xyz="0 0 0.0515" rpy="0 0 0"/>
      <geometry><cylinder radius="0.074" length="0.135"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0515" rpy="0 0 0"/>
      <geometry><cylinder radius="0.074" length="0.135"/></geometry>
    </collision>
    <!-- slanted middle: cylinder from (0,0.0335,0.051) to (0,0.132,0.016), r=0.069 -->
    <visual>
      <origin xyz="0 0.08275 0.0335" rpy="1.229381137 0 0"/>
      <geometry><cylinder radius="0.069" length="0.104533"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.08275 0.0335" rpy="1.229381137 0 0"/>
      <geometry><cylinder radius="0.069" length="0.104533"/></geometry>
    </collision>
    <!-- joint a5 end: cylinder about y (the a5 axis), r=0.077, y 0.109..0.1885 (joint a5 at y=0.1845) -->
    <visual>
      <origin xyz="0 0.14875 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.077" length="0.0795"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.14875 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.077" length="0.0795"/></geometry>
    </collision>
  </link>

  <joint name="joint_a5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.57079632679 3.14159265359 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="110" velocity="2.26892802759"/>
  </joint>
  <link name="iiwa_link_5">
    <inertial>
      <origin xyz="0.0001 0.0214 0.0754" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.0101" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.0045"/>
    </inertial>
    <!-- lower section: cylinder about the joint a5 axis (z), r=0.074, z -0.015..0.095 -->
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.074" length="0.11"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.074" length="0.11"/></geometry>
    </collision>
    <!-- slanted arm: cylinder from (0,0.010,0.055) to (0,0.103,0.161), r=0.054 -->
    <visual>
      <origin xyz="0 0.0565 0.108" rpy="-0.720164222 0 0"/>
      <geometry><cylinder radius="0.054" length="0.141014"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.0565 0.108" rpy="-0.720164222 0 0"/>
      <geometry><cylinder radius="0.054" length="0.141014"/></geometry>
    </collision>
    <!-- joint a6 fork: cylinder about the a6 axis (y, at z=0.2155), r=0.062, y 0.057..0.103 -->
    <visual>
      <origin xyz="0 0.08 0.2155" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.062" length="0.046"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.08 0.2155" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.062" length="0.046"/></geometry>
    </collision>
  </link>

  <joint name="joint_a6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="40" velocity="2.35619449019"/>
  </joint>
  <link name="iiwa_link_6">
    <inertial>
      <origin xyz="0 0.0006 0.0003" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0047"/>
    </inertial>
    <!-- wrist body along the joint a7 axis: cylinder about y, r=0.071, y -0.090..0.085 (joint a7 at y=0.081) -->
    <visual>
      <origin xyz="0 -0.0025 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.071" length="0.175"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0025 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.071" length="0.175"/></geometry>
    </collision>
    <!-- wrist body along the joint a6 axis: cylinder about z, r=0.071, z -0.075..0.069 (axis at y=-0.004) -->
    <visual>
      <origin xyz="0 -0.004 -0.003" rpy="0 0 0"/>
      <geometry><cylinder radius="0.071" length="0.144"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.004 -0.003" rpy="0 0 0"/>
      <geometry><cylinder radius="0.071" length="0.144"/></geometry>
    </collision>
  </link>

  <joint name="joint_a7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.57079632679 3.14159265359 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619099" upper="3.05432619099" effort="40" velocity="2.35619449019"/>
  </joint>
  <link name="iiwa_link_7">
    <inertial>
      <origin xyz="0 0 0.0173" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00021" ixy="0" ixz="0" iyy="0.00021" iyz="0" izz="0.00033"/>
    </inertial>
    <!-- rotating housing: cylinder about z (the a7 axis), r=0.055, z -0.013..0.030 -->
    <visual>
      <origin xyz="0 0 0.0085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.043"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.043"/></geometry>
    </collision>
  </link>

  <!-- media flange: frame on the flange face, 0.045 m after joint A7 -->
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <link name="iiwa_link_ee">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
    <!-- flange plate: cylinder about z, r=0.051, from 0.025 below to 0.003 above the flange face (link_7 z 0.020..0.048) -->
    <visual>
      <origin xyz="0 0 -0.011" rpy="0 0 0"/>
      <geometry><cylinder radius="0.051" length="0.028"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.011" rpy="0 0 0"/>
      <geometry><cylinder radius="0.051" length="0.028"/></geometry>
    </collision>
  </link>
</robot>
