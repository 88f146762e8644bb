<?xml version="1.0"?>
<!-- raygrasp built-in hand "dlr4": four identical 3-DoF fingers after the DLR Hand II
     (Butterfass, Grebenstein, Liu, Hirzinger, ICRA 2001; DLR's data sheet of the DLR Hand II).
     See dlr4.yaml for the figures and sources. Each finger: abduction (x), proximal flexion,
     middle flexion, distal flexion (coupled 1:1 to the middle joint in dlr4.yaml); links 75 / 40 /
     40 mm, the pad centre 30 mm along the distal link. Finger frames: z along the extended finger,
     -x = palmar side. -->
<robot name="dlr4">
  <link name="palm">
    <collision><origin xyz="0 0 -0.015"/><geometry><box size="0.10 0.13 0.03"/></geometry></collision>
  </link>
  <link name="thumb_base"/>
  <joint name="thumb_abduction" type="revolute">
    <parent link="palm"/><child link="thumb_base"/>
    <origin xyz="-0.04 0 0.01" rpy="0 0 3.14159265358979"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6458" upper="0.6458" effort="10" velocity="1"/>
  </joint>
  <link name="thumb_proximal">
    <collision><origin xyz="0 0 0.0375"/><geometry><cylinder radius="0.008" length="0.075"/></geometry></collision>
  </link>
  <joint name="thumb_proximal_flex" type="revolute">
    <parent link="thumb_base"/><child link="thumb_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9599" upper="1.3090" effort="10" velocity="1"/>
  </joint>
  <link name="thumb_middle">
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision>
  </link>
  <joint name="thumb_middle_flex" type="revolute">
    <parent link="thumb_proximal"/><child link="thumb_middle"/>
    <origin xyz="0 0 0.075" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="thumb_distal">
    <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision>
  </link>
  <joint name="thumb_distal_flex" type="revolute">
    <parent link="thumb_middle"/><child link="thumb_distal"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="thumb_pad"/>
  <joint name="thumb_pad_fixed" type="fixed">
    <parent link="thumb_distal"/><child link="thumb_pad"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
  <link name="index_base"/>
  <joint name="index_abduction" type="revolute">
    <parent link="palm"/><child link="index_base"/>
    <origin xyz="0.03 -0.035 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6458" upper="0.6458" effort="10" velocity="1"/>
  </joint>
  <link name="index_proximal">
    <collision><origin xyz="0 0 0.0375"/><geometry><cylinder radius="0.008" length="0.075"/></geometry></collision>
  </link>
  <joint name="index_proximal_flex" type="revolute">
    <parent link="index_base"/><child link="index_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9599" upper="1.3090" effort="10" velocity="1"/>
  </joint>
  <link name="index_middle">
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision>
  </link>
  <joint name="index_middle_flex" type="revolute">
    <parent link="index_proximal"/><child link="index_middle"/>
    <origin xyz="0 0 0.075" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="index_distal">
    <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision>
  </link>
  <joint name="index_distal_flex" type="revolute">
    <parent link="index_middle"/><child link="index_distal"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="index_pad"/>
  <joint name="index_pad_fixed" type="fixed">
    <parent link="index_distal"/><child link="index_pad"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
  <link name="middle_base"/>
  <joint name="middle_abduction" type="revolute">
    <parent link="palm"/><child link="middle_base"/>
    <origin xyz="0.03 0 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6458" upper="0.6458" effort="10" velocity="1"/>
  </joint>
  <link name="middle_proximal">
    <collision><origin xyz="0 0 0.0375"/><geometry><cylinder radius="0.008" length="0.075"/></geometry></collision>
  </link>
  <joint name="middle_proximal_flex" type="revolute">
    <parent link="middle_base"/><child link="middle_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9599" upper="1.3090" effort="10" velocity="1"/>
  </joint>
  <link name="middle_middle">
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision>
  </link>
  <joint name="middle_middle_flex" type="revolute">
    <parent link="middle_proximal"/><child link="middle_middle"/>
    <origin xyz="0 0 0.075" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="middle_distal">
    <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision>
  </link>
  <joint name="middle_distal_flex" type="revolute">
    <parent link="middle_middle"/><child link="middle_distal"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="middle_pad"/>
  <joint name="middle_pad_fixed" type="fixed">
    <parent link="middle_distal"/><child link="middle_pad"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
  <link name="ring_base"/>
  <joint name="ring_abduction" type="revolute">
    <parent link="palm"/><child link="ring_base"/>
    <origin xyz="0.03 0.035 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6458" upper="0.6458" effort="10" velocity="1"/>
  </joint>
  <link name="ring_proximal">
    <collision><origin xyz="0 0 0.0375"/><geometry><cylinder radius="0.008" length="0.075"/></geometry></collision>
  </link>
  <joint name="ring_proximal_flex" type="revolute">
    <parent link="ring_base"/><child link="ring_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9599" upper="1.3090" effort="10" velocity="1"/>
  </joint>
  <link name="ring_middle">
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision>
  </link>
  <joint name="ring_middle_flex" type="revolute">
    <parent link="ring_proximal"/><child link="ring_middle"/>
    <origin xyz="0 0 0.075" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="ring_distal">
    <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision>
  </link>
  <joint name="ring_distal_flex" type="revolute">
    <parent link="ring_middle"/><child link="ring_distal"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3491" upper="1.8326" effort="10" velocity="1"/>
  </joint>
  <link name="ring_pad"/>
  <joint name="ring_pad_fixed" type="fixed">
    <parent link="ring_distal"/><child link="ring_pad"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
</robot>
