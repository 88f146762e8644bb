# raygrasp built-in hand "three_finger": a Barrett-like three-finger hand.
# Source for the figures: Barrett Technology, "BH8-Series User Manual" (BH8-282 kinematics:
# spread axes 25 mm from the palm centre, inner flexion axis 50 mm out, inner link 70 mm, outer
# link ~50 mm to the tip, inner flexion 0..140 deg, spread 0..180 deg, outer link coupled to the
# inner one with a fixed bend). Simplifications: the two spread joints are independent here (the
# real hand couples them symmetrically), the coupling is linear (outer = inner / 3 + 40 deg), and
# the palm is a 60 mm-radius cylinder.
name: three_finger
urdf: three_finger.urdf
palm_link: palm
approach_axis: [0, 0, 1]
pad_radius_m: 0.009
pad_normal_axis: [-0.70710678, 0, 0.70710678]
max_pad_angle_deg: 60
spread: {min_m: 0.02, max_m: 0.22}
fingers:
  - {name: thumb, tip_link: thumb_pad}
  - {name: finger1, tip_link: finger1_pad}
  - {name: finger2, tip_link: finger2_pad}
couplings:
  - {joint: thumb_outer, master: thumb_inner, ratio: 0.3333333333, offset: 0.6981317}
  - {joint: finger1_outer, master: finger1_inner, ratio: 0.3333333333, offset: 0.6981317}
  - {joint: finger2_outer, master: finger2_inner, ratio: 0.3333333333, offset: 0.6981317}
# Closing motion of the hand-first generators (issue 14): the inner joints flex (the outer
# joints follow through the coupling); the spread joints keep their preshape value.
closing: {thumb_inner: 2.4435, finger1_inner: 2.4435, finger2_inner: 2.4435}
# Preshapes (radians; joints not named take the "open" value: inner joints straight, spread at
# mid-range). cylindrical: both fingers opposite the thumb (spread 0); spherical: fingers 60 deg
# round, three-fold symmetric; pinch: cylindrical with the inner joints 30 deg flexed; wide: the
# fingers spread 90 deg to face each other (bases 150 mm apart, ~78 mm between their pads), the
# thumb closing across them: the only opening wider than the ~28 mm between the pads of the
# others, whose open fingertips lean inwards by the outer joints' 40 deg offset.
preshapes:
  - name: cylindrical
    joints: {finger1_spread: 0.0, finger2_spread: 0.0}
  - name: spherical
    joints: {finger1_spread: 1.0472, finger2_spread: 1.0472}
  - name: pinch
    joints: {finger1_spread: 0.0, finger2_spread: 0.0, thumb_inner: 0.5236, finger1_inner: 0.5236, finger2_inner: 0.5236}
  - name: wide
    joints: {finger1_spread: 1.5708, finger2_spread: 1.5708}
