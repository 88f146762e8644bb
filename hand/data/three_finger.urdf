<?xml version="1.0"?>
<!-- raygrasp built-in hand "three_finger": a Barrett BH8-282-like hand. See three_finger.yaml for
     the figures and sources. finger1/finger2 rotate about the palm normal (spread) and each has an
     inner and an outer flexion joint (outer coupled to inner in the YAML); the thumb (the Barrett F3)
     has no spread. Finger frames: z along the extended finger, -x = palmar side. The inner joints'
     origins pitch the finger 85 deg out from standing along the approach, so joint zero is the
     BH8-282's open hand (fingers across the palm, 5 deg up; three_finger.yaml). -->
<robot name="three_finger">
  <link name="palm">
    <collision><origin xyz="0 0 -0.04"/><geometry><cylinder radius="0.06" length="0.08"/></geometry></collision>
  </link>
  <joint name="thumb_inner" type="revolute">
    <parent link="palm"/><child link="thumb_inner_link"/>
    <origin xyz="-0.05 0 0.005" rpy="0 1.48352986 3.14159265358979"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0000" upper="2.4435" effort="10" velocity="1"/>
  </joint>
  <link name="thumb_inner_link">
    <collision><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.009" length="0.07"/></geometry></collision>
  </link>
  <joint name="thumb_outer" type="revolute">
    <parent link="thumb_inner_link"/><child link="thumb_outer_link"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0000" upper="1.5708" effort="10" velocity="1"/>
  </joint>
  <link name="thumb_outer_link">
    <collision><origin xyz="0 0 0.021"/><geometry><cylinder radius="0.009" length="0.042"/></geometry></collision>
  </link>
  <link name="thumb_pad"/>
  <joint name="thumb_pad_fixed" type="fixed">
    <parent link="thumb_outer_link"/><child link="thumb_pad"/>
    <origin xyz="0 0 0.042" rpy="0 0 0"/>
  </joint>
  <link name="finger1_knuckle"/>
  <joint name="finger1_spread" type="revolute">
    <parent link="palm"/><child link="finger1_knuckle"/>
    <origin xyz="0 0.025 0.005" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0000" upper="3.1416" effort="10" velocity="1"/>
  </joint>
  <joint name="finger1_inner" type="revolute">
    <parent link="finger1_knuckle"/><child link="finger1_inner_link"/>
    <origin xyz="0.05 0 0" rpy="0 1.48352986 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0000" upper="2.4435" effort="10" velocity="1"/>
  </joint>
  <link name="finger1_inner_link">
    <collision><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.009" length="0.07"/></geometry></collision>
  </link>
  <joint name="finger1_outer" type="revolute">
    <parent link="finger1_inner_link"/><child link="finger1_outer_link"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0000" upper="1.5708" effort="10" velocity="1"/>
  </joint>
  <link name="finger1_outer_link">
    <collision><origin xyz="0 0 0.021"/><geometry><cylinder radius="0.009" length="0.042"/></geometry></collision>
  </link>
  <link name="finger1_pad"/>
  <joint name="finger1_pad_fixed" type="fixed">
    <parent link="finger1_outer_link"/><child link="finger1_pad"/>
    <origin xyz="0 0 0.042" rpy="0 0 0"/>
  </joint>
  <link name="finger2_knuckle"/>
  <joint name="finger2_spread" type="revolute">
    <parent link="palm"/><child link="finger2_knuckle"/>
    <origin xyz="0 -0.025 0.005" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0000" upper="3.1416" effort="10" velocity="1"/>
  </joint>
  <joint name="finger2_inner" type="revolute">
    <parent link="finger2_knuckle"/><child link="finger2_inner_link"/>
    <origin xyz="0.05 0 0" rpy="0 1.48352986 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0000" upper="2.4435" effort="10" velocity="1"/>
  </joint>
  <link name="finger2_inner_link">
    <collision><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.009" length="0.07"/></geometry></collision>
  </link>
  <joint name="finger2_outer" type="revolute">
    <parent link="finger2_inner_link"/><child link="finger2_outer_link"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0000" upper="1.5708" effort="10" velocity="1"/>
  </joint>
  <link name="finger2_outer_link">
    <collision><origin xyz="0 0 0.021"/><geometry><cylinder radius="0.009" length="0.042"/></geometry></collision>
  </link>
  <link name="finger2_pad"/>
  <joint name="finger2_pad_fixed" type="fixed">
    <parent link="finger2_outer_link"/><child link="finger2_pad"/>
    <origin xyz="0 0 0.042" rpy="0 0 0"/>
  </joint>
</robot>
