<?xml version="1.0"?>
<!-- Test description for pbd-dualarm (not a real robot): two different 6-dof arms on a fixed
     base, no torso; continuous, revolute and prismatic joints, tilted mounts, oblique axes,
     rotated inertial frames with products of inertia, a fixed side branch with mass.
     Inertias are arbitrary but physically consistent (positive definite, triangle inequality). -->
<robot name="two_arm6">
  <mujoco>
    <compiler discardvisual="false" fusestatic="false"/>
  </mujoco>
  <link name="base_link"/>
  <link name="a_link0">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="a_mount" type="fixed">
    <parent link="base_link"/>
    <child link="a_link0"/>
    <origin xyz="0.1 0.3 0.5" rpy="0.3 -0.2 0.1"/>
  </joint>
  <link name="a_link1">
    <inertial>
      <origin xyz="0.01 0.02 0.08" rpy="0.1 0.2 0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/>
    </inertial>
  </link>
  <joint name="a_j1" type="continuous">
    <parent link="a_link0"/>
    <child link="a_link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="50" velocity="2"/>
  </joint>
  <link name="a_link2">
    <inertial>
      <origin xyz="0.0 -0.01 0.17" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/>
    </inertial>
  </link>
  <joint name="a_j2" type="revolute">
    <parent link="a_link1"/>
    <child link="a_link2"/>
    <origin xyz="0.05 0 0.12" rpy="0 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="80" velocity="2.0"/>
  </joint>
  <link name="a_link3">
    <inertial>
      <origin xyz="0.01 0 0.1" rpy="0.2 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.012" ixy="-0.0005" ixz="0.0008" iyy="0.01" iyz="0.0003" izz="0.006"/>
    </inertial>
  </link>
  <joint name="a_j3" type="prismatic">
    <parent link="a_link2"/>
    <child link="a_link3"/>
    <origin xyz="0 0.02 0.35" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.2" effort="200" velocity="0.5"/>
  </joint>
  <link name="a_link4">
    <inertial>
      <origin xyz="0 0.02 0.1" rpy="0 0.3 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.012" ixy="-0.0005" ixz="0.0008" iyy="0.01" iyz="0.0003" izz="0.006"/>
    </inertial>
  </link>
  <joint name="a_j4" type="revolute">
    <parent link="a_link3"/>
    <child link="a_link4"/>
    <origin xyz="0 0 0.3" rpy="0.2 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="3.0"/>
  </joint>
  <link name="a_link5">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.005" iyz="-0.0003" izz="0.003"/>
    </inertial>
  </link>
  <joint name="a_j5" type="revolute">
    <parent link="a_link4"/>
    <child link="a_link5"/>
    <origin xyz="0.03 0 0.2" rpy="0 0 0"/>
    <axis xyz="0.6 0.8 0"/>
    <limit lower="-2.0" upper="2.0" effort="30" velocity="3.0"/>
  </joint>
  <link name="a_link6">
    <inertial>
      <origin xyz="0.01 0 0.03" rpy="0.1 0.1 0.1"/>
      <mass value="0.4"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.005" iyz="-0.0003" izz="0.003"/>
    </inertial>
  </link>
  <joint name="a_j6" type="revolute">
    <parent link="a_link5"/>
    <child link="a_link6"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="4.0"/>
  </joint>
  <link name="arm_a_tcp"/>
  <joint name="a_tcp_joint" type="fixed">
    <parent link="a_link6"/>
    <child link="arm_a_tcp"/>
    <origin xyz="0.02 0.01 0.15" rpy="0.1 0.2 -0.3"/>
  </joint>
  <link name="a_camera">
    <inertial>
      <origin xyz="0.01 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="a_camera_joint" type="fixed">
    <parent link="a_link3"/>
    <child link="a_camera"/>
    <origin xyz="0.05 0.05 0.1" rpy="0 0.5 0"/>
  </joint>
  <link name="b_link0">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="b_mount" type="fixed">
    <parent link="base_link"/>
    <child link="b_link0"/>
    <origin xyz="0.0 -0.35 0.45" rpy="-0.4 0.1 0.0"/>
  </joint>
  <link name="b_link1">
    <inertial>
      <origin xyz="0 0.01 0.05" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/>
    </inertial>
  </link>
  <joint name="b_j1" type="revolute">
    <parent link="b_link0"/>
    <child link="b_link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2.0"/>
  </joint>
  <link name="b_link2">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0.05 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/>
    </inertial>
  </link>
  <joint name="b_j2" type="revolute">
    <parent link="b_link1"/>
    <child link="b_link2"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="2.0" effort="100" velocity="2.0"/>
  </joint>
  <link name="b_link3">
    <inertial>
      <origin xyz="0.02 0 0.15" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.012" ixy="-0.0005" ixz="0.0008" iyy="0.01" iyz="0.0003" izz="0.006"/>
    </inertial>
  </link>
  <joint name="b_j3" type="revolute">
    <parent link="b_link2"/>
    <child link="b_link3"/>
    <origin xyz="0 0 0.42" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="2.5"/>
  </joint>
  <link name="b_link4">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0.4"/>
      <mass value="1.1"/>
      <inertia ixx="0.012" ixy="-0.0005" ixz="0.0008" iyy="0.01" iyz="0.0003" izz="0.006"/>
    </inertial>
  </link>
  <joint name="b_j4" type="continuous">
    <parent link="b_link3"/>
    <child link="b_link4"/>
    <origin xyz="0 0 0.33" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit effort="50" velocity="2"/>
  </joint>
  <link name="b_link5">
    <inertial>
      <origin xyz="0 0.01 0.03" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.005" iyz="-0.0003" izz="0.003"/>
    </inertial>
  </link>
  <joint name="b_j5" type="revolute">
    <parent link="b_link4"/>
    <child link="b_link5"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.0" upper="2.0" effort="20" velocity="3.0"/>
  </joint>
  <link name="b_link6">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0001" iyy="0.005" iyz="-0.0003" izz="0.003"/>
    </inertial>
  </link>
  <joint name="b_j6" type="revolute">
    <parent link="b_link5"/>
    <child link="b_link6"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="4.0"/>
  </joint>
  <link name="arm_b_tcp"/>
  <joint name="b_tcp_joint" type="fixed">
    <parent link="b_link6"/>
    <child link="arm_b_tcp"/>
    <origin xyz="0 0.03 0.2" rpy="-0.2 0 0.4"/>
  </joint>
</robot>
