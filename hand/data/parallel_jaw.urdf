<?xml version="1.0"?>
<!-- raygrasp built-in hand "parallel_jaw": a two-finger parallel gripper with Franka-Hand-like
     dimensions (80 mm stroke, 40 mm per finger). See parallel_jaw.yaml. The palm frame is the flange;
     z is the approach direction, the fingers close along y. Finger frames: -y = towards the other finger. -->
<robot name="parallel_jaw">
  <link name="hand">
    <collision><origin xyz="0 0 0.0292"/><geometry><box size="0.06 0.20 0.0584"/></geometry></collision>
  </link>
  <joint name="finger1_joint" type="prismatic">
    <parent link="hand"/><child link="finger1"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0000" upper="0.0400" effort="10" velocity="1"/>
  </joint>
  <link name="finger1">
    <collision><origin xyz="0 0.014 0.025"/><geometry><box size="0.02 0.012 0.05"/></geometry></collision>
  </link>
  <link name="finger1_pad"/>
  <joint name="finger1_pad_fixed" type="fixed">
    <parent link="finger1"/><child link="finger1_pad"/>
    <origin xyz="0 0.008 0.045" rpy="0 0 0"/>
  </joint>
  <joint name="finger2_joint" type="prismatic">
    <parent link="hand"/><child link="finger2"/>
    <origin xyz="0 0 0.0584" rpy="0 0 3.14159265358979"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0000" upper="0.0400" effort="10" velocity="1"/>
  </joint>
  <link name="finger2">
    <collision><origin xyz="0 0.014 0.025"/><geometry><box size="0.02 0.012 0.05"/></geometry></collision>
  </link>
  <link name="finger2_pad"/>
  <joint name="finger2_pad_fixed" type="fixed">
    <parent link="finger2"/><child link="finger2_pad"/>
    <origin xyz="0 0.008 0.045" rpy="0 0 0"/>
  </joint>
</robot>
