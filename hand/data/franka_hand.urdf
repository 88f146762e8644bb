<?xml version="1.0" encoding="utf-8"?>
<!-- The Franka Hand as franka_description publishes it (frankaemika/franka_ros, Apache License 2.0,
     see franka_description/LICENSE and franka_description/README.md): franka_hand.xacro's macro
     expanded by hand for arm_id="panda", connected_to="" (no arm), gazebo=false. Collision
     geometry, joints, limits and the mimic are the upstream values, unchanged. Left out: the
     visual meshes (package://franka_description/meshes/visual/*.dae, not shipped) and the link
     panda_hand_sc with its capsules (utils.xacro link_with_sc: the arm controller's coarse
     self-collision volumes, grown by safety_distance; not the hand's surface). -->
<robot name="hand">
  <link name="panda_hand">
    <collision>
      <geometry>
        <mesh filename="package://franka_description/meshes/collision/hand.stl"/>
      </geometry>
    </collision>
  </link>
  <!-- Define the hand_tcp frame -->
  <link name="panda_hand_tcp"/>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
  </joint>
  <link name="panda_leftfinger">
    <!-- screw mount -->
    <collision>
      <origin xyz="0 18.5e-3 11e-3" rpy="0 0 0"/>
      <geometry>
        <box size="22e-3 15e-3 20e-3"/>
      </geometry>
    </collision>
    <!-- cartriage sledge -->
    <collision>
      <origin xyz="0 6.8e-3 2.2e-3" rpy="0 0 0"/>
      <geometry>
        <box size="22e-3 8.8e-3 3.8e-3"/>
      </geometry>
    </collision>
    <!-- diagonal finger -->
    <collision>
      <origin xyz="0 15.9e-3 28.35e-3" rpy="0.5235987755982988 0 0"/>
      <geometry>
        <box size="17.5e-3 7e-3 23.5e-3"/>
      </geometry>
    </collision>
    <!-- rubber tip with which to grasp -->
    <collision>
      <origin xyz="0 7.58e-3 45.25e-3" rpy="0 0 0"/>
      <geometry>
        <box size="17.5e-3 15.2e-3 18.5e-3"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_rightfinger">
    <!-- screw mount -->
    <collision>
      <origin xyz="0 -18.5e-3 11e-3" rpy="0 0 0"/>
      <geometry>
        <box size="22e-3 15e-3 20e-3"/>
      </geometry>
    </collision>
    <!-- cartriage sledge -->
    <collision>
      <origin xyz="0 -6.8e-3 2.2e-3" rpy="0 0 0"/>
      <geometry>
        <box size="22e-3 8.8e-3 3.8e-3"/>
      </geometry>
    </collision>
    <!-- diagonal finger -->
    <collision>
      <origin xyz="0 -15.9e-3 28.35e-3" rpy="-0.5235987755982988 0 0"/>
      <geometry>
        <box size="17.5e-3 7e-3 23.5e-3"/>
      </geometry>
    </collision>
    <!-- rubber tip with which to grasp -->
    <collision>
      <origin xyz="0 -7.58e-3 45.25e-3" rpy="0 0 0"/>
      <geometry>
        <box size="17.5e-3 15.2e-3 18.5e-3"/>
      </geometry>
    </collision>
  </link>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="0.0" upper="0.04" velocity="0.2"/>
    <dynamics damping="0.3"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="100" lower="0.0" upper="0.04" velocity="0.2"/>
    <mimic joint="panda_finger_joint1"/>
    <dynamics damping="0.3"/>
  </joint>
</robot>
