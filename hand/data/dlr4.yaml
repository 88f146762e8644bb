# raygrasp built-in hand "dlr4": a four-finger hand after the DLR Hand II, the hand of Borst,
# Fischer & Hirzinger (ICRA 1999).
# Sources: J. Butterfass, M. Grebenstein, H. Liu, G. Hirzinger, "DLR-Hand II: Next Generation of a
# Dextrous Robot Hand", ICRA 2001 (four identical modular fingers, 3 DoF each: a 2-DoF base joint
# for abduction and flexion, a middle joint, and a distal joint coupled 1:1 to the middle one);
# phalanx lengths 55 / 25 / 25 mm as given for the DLR/HIT Hand derived from it (Liu et al.,
# IROS 2008). Joint ranges (abduction +-30 deg, base flexion -10..90 deg, middle 0..110 deg) and
# the palm layout (thumb opposing three fingers spaced 35 mm) are plausible round figures chosen
# for raygrasp, not measurements of the real hand.
name: dlr4
urdf: dlr4.urdf
palm_link: palm
# Palm normal in the palm frame: from the palm towards the object (the approach direction).
approach_axis: [0, 0, 1]
# Fingertip pad: a sphere of this radius centred at each tip link's origin.
pad_radius_m: 0.010
# Direction the pad faces (towards the object) in each tip link's frame: palmar side of the tip.
pad_normal_axis: [-0.70710678, 0, 0.70710678]
# A contact is reachable only if the pad normal is within this angle of the inward surface normal.
max_pad_angle_deg: 60
# Pairwise fingertip contact distances the hand can realise (sampled from the kinematics).
spread: {min_m: 0.02, max_m: 0.19}
# Fingers in canonical order: the planner passes contact i to finger i (thumb first).
fingers:
  - {name: thumb, tip_link: thumb_pad}
  - {name: index, tip_link: index_pad}
  - {name: middle, tip_link: middle_pad}
  - {name: ring, tip_link: ring_pad}
# Coupled joints: joint = ratio * master + offset (same finger).
couplings:
  - {joint: thumb_distal_flex, master: thumb_middle_flex, ratio: 1.0, offset: 0.0}
  - {joint: index_distal_flex, master: index_middle_flex, ratio: 1.0, offset: 0.0}
  - {joint: middle_distal_flex, master: middle_middle_flex, ratio: 1.0, offset: 0.0}
  - {joint: ring_distal_flex, master: ring_middle_flex, ratio: 1.0, offset: 0.0}
# Closing motion of the hand-first generators (issue 14): each listed joint moves from its
# preshape value towards this one (the distal joints follow their coupled middle joints);
# abduction keeps its preshape value.
closing:
  thumb_proximal_flex: 1.5708
  thumb_middle_flex: 1.9199
  index_proximal_flex: 1.5708
  index_middle_flex: 1.9199
  middle_proximal_flex: 1.5708
  middle_middle_flex: 1.9199
  ring_proximal_flex: 1.5708
  ring_middle_flex: 1.9199
# Preshapes (radians; joints not named take the "open" value: flexion at the limit away from
# closing, abduction 0). cylindrical: fingers straight and parallel, slightly spread back (the
# widest opening, ~105 mm between thumb and fingertips); spherical: the same with index and ring
# abducted outwards; tripod: the same with index and ring abducted inwards (fingertips ~21 mm
# apart, the pads not quite touching), so all three meet a ball narrower than their 70 mm row;
# pinch: fingers slightly flexed (~35 mm between the tips), for small objects.
preshapes:
  - name: cylindrical
    joints: {}
  - name: spherical
    joints: {index_abduction: 0.35, ring_abduction: -0.35}
  - name: tripod
    joints: {index_abduction: -0.13, ring_abduction: 0.13}
  - name: pinch
    joints: {thumb_proximal_flex: 0.1, thumb_middle_flex: 0.1, index_proximal_flex: 0.1, index_middle_flex: 0.1,
             middle_proximal_flex: 0.1, middle_middle_flex: 0.1, ring_proximal_flex: 0.1, ring_middle_flex: 0.1}
