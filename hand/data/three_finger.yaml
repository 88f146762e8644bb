# raygrasp built-in hand "three_finger": a Barrett-like three-finger hand.
# Source for the figures: Barrett Technology, "BH8-Series User Manual" (BH8-282 kinematics:
# spread axes 25 mm from the palm centre, inner flexion axis 50 mm out, inner link 70 mm, outer
# link ~50 mm to the tip, inner flexion 0..140 deg, spread 0..180 deg, outer link coupled to the
# inner one with a fixed bend), and GraspIt!'s Barrett model (graspit-simulator/graspit,
# models/robots/Barrett/Barrett.xml: DH theta of the inner joint d + 5 deg from the palm's
# radial direction, of the outer joint d / 3 + 40 deg). Joint zero is therefore the BH8's open
# hand: each finger reaches out across the palm, 5 deg up towards the approach side, its outer
# link bent a further 40 deg up; flexing the inner joint by ~85 deg stands the inner link along
# the approach, and 140 deg curls the fingertips in over the palm. The URDF puts that zero in
# the inner joints' origins (pitch 85 deg about the flexion axis from the finger standing
# straight up). Simplifications: the two spread joints are independent here (the real hand
# couples them symmetrically), the coupling is linear (outer = inner / 3 + 40 deg), and the palm
# is a 60 mm-radius cylinder.
name: three_finger
urdf: three_finger.urdf
palm_link: palm
approach_axis: [0, 0, 1]
pad_radius_m: 0.009
pad_normal_axis: [-0.70710678, 0, 0.70710678]
max_pad_angle_deg: 60
spread: {min_m: 0.02, max_m: 0.34}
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
# Preshapes (radians; joints not named take the "open" value: inner joints at 0, the flat open
# hand, spread at mid-range), as a BH8 is pre-flexed before it closes on an object: the open pads
# reach ~100 mm (cylindrical, inner 30 deg: pads ~200 mm apart), 45 deg (spherical, wide:
# ~150 mm), 55 deg (pinch: ~110 mm) and 70 deg (tip: ~55 mm) out from the palm's axis, so the
# pads close on sections from a few mm to over 100 mm across. cylindrical and pinch: both
# fingers opposite the thumb (spread 0); spherical: fingers 60 deg round, three-fold symmetric;
# wide: the fingers spread 90 deg to face each other, the thumb closing across them; tip: pinch
# pre-flexed 70 deg, for small bodies and thin ones lying on a table.
preshapes:
  - name: cylindrical
    joints: {finger1_spread: 0.0, finger2_spread: 0.0, thumb_inner: 0.5236, finger1_inner: 0.5236, finger2_inner: 0.5236}
  - name: spherical
    joints: {finger1_spread: 1.0472, finger2_spread: 1.0472, thumb_inner: 0.7854, finger1_inner: 0.7854, finger2_inner: 0.7854}
  - name: pinch
    joints: {finger1_spread: 0.0, finger2_spread: 0.0, thumb_inner: 0.9599, finger1_inner: 0.9599, finger2_inner: 0.9599}
  - name: wide
    joints: {finger1_spread: 1.5708, finger2_spread: 1.5708, thumb_inner: 0.7854, finger1_inner: 0.7854, finger2_inner: 0.7854}
  - name: tip
    joints: {finger1_spread: 0.0, finger2_spread: 0.0, thumb_inner: 1.2217, finger1_inner: 1.2217, finger2_inner: 1.2217}
