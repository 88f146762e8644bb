# raygrasp built-in hand "parallel_jaw": a two-finger parallel gripper with Franka-Hand-like
# dimensions. Source: Franka Emika, "Panda / Franka Hand" datasheet and the franka_description
# URDF (each finger a prismatic joint of 0..40 mm, i.e. an 80 mm stroke; finger joints 58.4 mm
# above the flange; tool centre point 103.4 mm above the flange; hand body about 200 x 60 mm).
# The flat finger pads are modelled as 8 mm-radius spheres whose surface is the pad face.
name: parallel_jaw
urdf: parallel_jaw.urdf
palm_link: hand
approach_axis: [0, 0, 1]
pad_radius_m: 0.008
# The flat rubber pads are soft contacts: the patch a pad presses on a rigid, curved object is
# taken as a uniform-pressure disc of this radius (a round figure well inside the Franka pad's
# ~20 mm face, chosen for raygrasp, not measured), so the planner's torsional friction is
# gamma = (2/3) mu a (DESIGN.md "Contact models").
pad_contact_radius_m: 0.005
pad_normal_axis: [0, -1, 0]
max_pad_angle_deg: 30
spread: {min_m: 0.004, max_m: 0.08}
fingers:
  - {name: finger1, tip_link: finger1_pad}
  - {name: finger2, tip_link: finger2_pad}
# Closing motion of the hand-first generators (issue 14): both fingers close to the centre.
closing: {finger1_joint: 0.0, finger2_joint: 0.0}
# The jaw's one preshape: fully open (80 mm between the pads).
preshapes:
  - name: open
    joints: {finger1_joint: 0.04, finger2_joint: 0.04}
