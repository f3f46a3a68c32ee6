<?xml version="1.0"?>
<!--
  UR10 on its pedestal with a suction cup end-effector (pickplace_pkg). Plain URDF (no xacro).

  Kinematics: the official UR10 parameters d1 = 0.1273, a2 = -0.612, a3 = -0.5723, d4 = 0.163941,
  d5 = 0.1157, d6 = 0.0922, laid out in the classic ur_description link frames (the convention of
  example-robot-data's ur10_robot.urdf, which test_ur10_kinematics_reference.py checks against to
  1e-6): at the zero configuration the arm is stretched along +x of base_link and tool0 points
  along +y. d4 is split into the physical lateral offsets of the shoulder (0.220941), elbow
  (-0.1719) and wrist 1 (0.1149) so that the collision primitives sit where the real link
  housings are: 0.220941 - 0.1719 + 0.1149 = 0.163941.
  The real controller's "Base" frame is base_link turned by pi about z (link `base` below).

  Limits: all joints +-2 pi (the UR10's hardware range) except the elbow, +-pi: beyond +-pi the
  forearm folds through the upper arm, so no valid configuration is lost, and planners and IK
  see half as many elbow branches. Velocities are the UR10 maxima (2.16, 2.16, 3.15, 3.2, 3.2,
  3.2 rad/s); efforts are the rated joint torques (330, 330, 150, 56, 56, 56 N m).

  Inertials: UR10 link masses; inertias are solid cylinders of each link's main housing about
  its centre of mass (good enough for the simulator's position control; not identified values).

  Collision geometry: primitives only (cylinders and boxes), fitted to the UR10 collision meshes
  in link frames: every mesh point lies within 3 mm of the primitives. Adjacent links overlap at
  their joints (handled by the allowed-collision matrix); non-adjacent links do not overlap at
  the zero configuration.

  End-effector (pick-and-place suction cup): a cylinder r = 0.025, 0.10 long along tool0 z
  (vacuum generator, stem and bellows cup in one), link `suction_cup`; at its lip (0.10 along
  tool0 z):
    suction_tip           tool0 orientation, z out of the cup; the planning end-effector link.
  Every frame link has a small inertial: PyBullet merges or drops massless fixed links.
-->
<robot name="ur10_suction">

  <material name="pedestal_grey"><color rgba="0.30 0.30 0.32 1.0"/></material>
  <material name="ur_blue"><color rgba="0.45 0.60 0.80 1.0"/></material>
  <material name="ur_grey"><color rgba="0.75 0.75 0.76 1.0"/></material>
  <material name="ur_dark"><color rgba="0.20 0.20 0.22 1.0"/></material>
  <material name="cup_black"><color rgba="0.10 0.10 0.12 1.0"/></material>

  <link name="world"/>

  <!-- Pedestal: frame on the floor under base_link; box 0.30 x 0.30 x 0.80, top at z = 0.80
       (config/cgras_cell.yaml robot_pedestal, xy = [0, 0]). -->
  <joint name="world_to_robot_pedestal" type="fixed">
    <parent link="world"/>
    <child link="robot_pedestal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="robot_pedestal">
    <inertial>
      <!-- 60 kg steel column; static, attached to the world -->
      <origin xyz="0 0 0.40" rpy="0 0 0"/>
      <mass value="60.0"/>
      <inertia ixx="3.65" ixy="0" ixz="0" iyy="3.65" iyz="0" izz="0.90"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.40" rpy="0 0 0"/>
      <geometry><box size="0.30 0.30 0.80"/></geometry>
      <material name="pedestal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.40" rpy="0 0 0"/>
      <geometry><box size="0.30 0.30 0.80"/></geometry>
    </collision>
  </link>

  <joint name="robot_pedestal_to_base_link" type="fixed">
    <parent link="robot_pedestal"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.80" rpy="0 0 0"/>
  </joint>

  <!-- Base: rounded square 0.15 x 0.15, 0.038 high, cable connector out to y = -0.092. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.019" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0061063" ixy="0" ixz="0" iyy="0.0061063" iyz="0" izz="0.01125"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0085 0.019" rpy="0 0 0"/>
      <geometry><box size="0.15 0.167 0.038"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0085 0.019" rpy="0 0 0"/>
      <geometry><box size="0.15 0.167 0.038"/></geometry>
    </collision>
  </link>

  <!-- The UR controller's Base frame (x and y of base_link reversed). -->
  <joint name="base_link_to_base" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="base">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>

  <!-- d1 = 0.1273 -->
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1273" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330.0" velocity="2.16"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Shoulder: pan-motor drum along z (r 0.075, z -0.089 .. 0.088) and the lift-motor drum
       along y out to y = 0.086. -->
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="7.778"/>
      <inertia ixx="0.031244" ixy="0" ixz="0" iyy="0.031244" iyz="0" izz="0.021876"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0755" length="0.177"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0.043 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0755" length="0.086"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0755" length="0.177"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.043 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0755" length="0.086"/></geometry>
    </collision>
  </link>

  <!-- Shoulder lateral offset 0.220941; the pitch of pi/2 makes upper_arm_link z run along the arm. -->
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.220941 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330.0" velocity="2.16"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Upper arm (|a2| = 0.612 along z): lift-motor drum along y, a collar, the tube (r 0.055,
       offset y = -0.045), a collar and the elbow drum along y at z = 0.612. -->
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0 -0.045 0.306" rpy="0 0 0"/>
      <mass value="12.93"/>
      <inertia ixx="0.421754" ixy="0" ixz="0" iyy="0.421754" iyz="0" izz="0.036366"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0465 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0755" length="0.177"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual>
      <origin xyz="0 -0.045 0.33" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.54"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 -0.041 0.612" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0615" length="0.128"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0465 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0755" length="0.177"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.045 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0755" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.045 0.33" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.54"/></geometry>
    </collision>
    <collision>
      <!-- collar where the tube widens into the elbow drum -->
      <origin xyz="0 -0.041 0.56" rpy="0 0 0"/>
      <geometry><cylinder radius="0.064" length="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.041 0.612" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0615" length="0.128"/></geometry>
    </collision>
  </link>

  <!-- Elbow lateral offset -0.1719, a2 = -0.612 along the arm. -->
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1719 0.612" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Forearm (|a3| = 0.5723 along z): elbow drum along y, a collar, the tube (r 0.045) and the
       wrist-1 drum along y at z = 0.5723. -->
  <link name="forearm_link">
    <inertial>
      <origin xyz="0 0 0.28615" rpy="0 0 0"/>
      <mass value="3.87"/>
      <inertia ixx="0.109111" ixy="0" ixz="0" iyy="0.109111" iyz="0" izz="0.006966"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.001 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0615" length="0.138"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.29" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.52"/></geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0.0015 0.5723" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.047" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 -0.001 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0615" length="0.138"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0605" length="0.10"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.29" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.52"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0015 0.5723" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.047" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- Wrist-1 lateral offset 0.1149 comes at the next joint; this pitch turns wrist_1_link z
       back across the arm. -->
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.5723" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Wrist 1: wrist-2 drum along z at y = 0.1149 plus the flat-faced neck back to y = 0.061. -->
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0.1149 0" rpy="0 0 0"/>
      <mass value="1.96"/>
      <inertia ixx="0.0033498" ixy="0" ixz="0" iyy="0.0033498" iyz="0" izz="0.0020737"/>
    </inertial>
    <visual>
      <origin xyz="0 0.1149 0.0025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0465" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0.088 0.0025" rpy="0 0 0"/>
      <geometry><box size="0.093 0.054 0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0.1149 0.0025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0465" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.088 0.0025" rpy="0 0 0"/>
      <geometry><box size="0.093 0.054 0.12"/></geometry>
    </collision>
  </link>

  <!-- 0.1149 lateral: with 0.220941 and -0.1719 this makes d4 = 0.163941. -->
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.1149 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Wrist 2: wrist-3 drum along y at z = 0.1157 plus the flat-faced neck back to z = 0.062. -->
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.1157" rpy="0 0 0"/>
      <mass value="1.96"/>
      <inertia ixx="0.0033498" ixy="0" ixz="0" iyy="0.0020737" iyz="0" izz="0.0033498"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0025 0.1157" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0465" length="0.12"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0.0025 0.0887" rpy="0 0 0"/>
      <geometry><box size="0.093 0.12 0.054"/></geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0.0025 0.1157" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0465" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.0025 0.0887" rpy="0 0 0"/>
      <geometry><box size="0.093 0.12 0.054"/></geometry>
    </collision>
  </link>

  <!-- d5 = 0.1157 -->
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.1157" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Wrist 3: the tool flange disc, y = 0.0614 .. 0.0922. -->
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0.0768 0" rpy="0 0 0"/>
      <mass value="0.202"/>
      <inertia ixx="0.00012252" ixy="0" ixz="0" iyy="0.00021372" iyz="0" izz="0.00012252"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0768 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0465" length="0.0308"/></geometry>
      <material name="ur_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.0768 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0465" length="0.0308"/></geometry>
    </collision>
  </link>

  <!-- d6 = 0.0922; tool0 z points out of the flange (wrist_3_link y). -->
  <joint name="wrist_3_link_to_tool0" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.0922 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="tool0">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>

  <!-- Suction cup. Its frame coincides with tool0, but its parent is wrist_3_link (as the CGRAS
       camera housing): PyBullet's self-collision skips only direct parent/child pairs. -->
  <joint name="wrist_3_link_to_suction_cup" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="suction_cup"/>
    <origin xyz="0 0.0922 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="suction_cup">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.10"/></geometry>
      <material name="cup_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.10"/></geometry>
    </collision>
  </link>

  <!-- Planning end-effector and tool frame: the cup's lip, tool0 orientation (z out of the cup). -->
  <joint name="suction_cup_to_suction_tip" type="fixed">
    <parent link="suction_cup"/>
    <child link="suction_tip"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
  </joint>
  <link name="suction_tip">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>

</robot>
