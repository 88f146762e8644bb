# raygrasp built-in hand "franka_hand": the Franka Emika Hand (the parallel gripper of the Panda
# and FR3 arms) from its upstream description, franka_hand.urdf (see franka_description/README.md).
# The URDF gives the body's mesh collision, the finger boxes, both prismatic joints (0 .. 40 mm
# each: an 80 mm stroke) and the mimic that couples them; this file adds only what a URDF cannot
# say. No spread limits: they are computed from the kinematics.
name: franka_hand
urdf: franka_hand.urdf
palm_link: panda_hand
approach_axis: [0, 0, 1]
# The rubber fingertip (a 17.5 x 15.2 x 18.5 mm box; its inner face is the finger frame's y = 0
# plane) holds a sphere of this radius whose surface meets the face at the box's centre.
pad_radius_m: 0.00748
pad_normal_axis: [0, -1, 0]
max_pad_angle_deg: 30
fingers:
  - {name: left, tip_link: panda_leftfinger, pad_origin_m: [0, 0.00748, 0.04525]}
  - {name: right, tip_link: panda_rightfinger, pad_normal_axis: [0, 1, 0], pad_origin_m: [0, -0.00748, 0.04525]}
