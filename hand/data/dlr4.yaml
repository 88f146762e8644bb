# raygrasp built-in hand "dlr4": a four-finger hand after the DLR Hand II, for the four-finger DLR
# hand the planner of Borst, Fischer & Hirzinger (ICRA 1999) was written for.
# Sources: DLR's "Data sheet of DLR Hand II" (https://www.dlr.de/rm-neu/en/desktopdefault.aspx/
# tabid-11671/6102_read-8922/): four identical fingers, 3 DoF each (a 2-DoF base joint for
# abduction and flexion, the medial and distal joints coupled 1:1), one more DoF in the palm;
# links proximal 75 mm, medial 40 mm, distal 40 mm; motion ranges abduction +-37 deg, proximal
# extension / flexion -55 / 75 deg, medial and distal -20 / 105 deg; and J. Butterfass,
# M. Grebenstein, H. Liu, G. Hirzinger, "DLR-Hand II: Next Generation of a Dextrous Robot Hand",
# ICRA 2001. The URDF takes the links and ranges as printed. The proximal joint's 55 deg of
# extension is more than a human finger's base joint allows, but its whole range (130 deg) is
# close to the medial joint's (125 deg) and no other source gives another, so it is used as
# printed (of the preshapes below only "wide" extends a base joint past 10 deg). Not from the
# data sheet: the pad (a 10 mm sphere centred 30 mm along the distal link, so it ends at the
# link's end), the links' collision cylinders (8 mm radius), and the palm layout (a 100 x 130 mm
# plate; thumb opposing three fingers spaced 35 mm, their bases 70 mm from the thumb's), round
# figures chosen for raygrasp. The palm's extra DoF is not modelled: the thumb stays fixed
# opposite the fingers.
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
# No `spread`: the pairwise fingertip contact distances are sampled from the kinematics.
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
# preshape value towards this one, its flexion limit (the distal joints follow their coupled
# middle joints); abduction keeps its preshape value.
closing:
  thumb_proximal_flex: 1.3090
  thumb_middle_flex: 1.8326
  index_proximal_flex: 1.3090
  index_middle_flex: 1.8326
  middle_proximal_flex: 1.3090
  middle_middle_flex: 1.8326
  ring_proximal_flex: 1.3090
  ring_middle_flex: 1.8326
# Preshapes (radians; joints not named take the "open" value: flexion at the limit away from
# closing, i.e. fully extended, abduction 0, so every preshape names its flexion joints).
# Openings are between the pads' surfaces across the approach, thumb against the fingers.
# cylindrical: fingers straight and parallel, spread back 10 deg at the base (~100 mm);
# spherical: the same with index and ring abducted outwards; tripod: the same with index and ring
# abducted inwards as far as the pads allow (their centres ~21 mm from the middle finger's, the
# pads not quite touching), so all three meet a ball narrower than their 70 mm row; pinch:
# fingers slightly flexed (~36 mm between the thumb's and the fingers' pad centres), for small
# objects; wide: the base joints at their extension limit and the middle joints flexed 27.5 deg,
# so the distal links lie along the approach again and the pads face across it as in the
# straight finger (~210 mm: boxes lying flat).
preshapes:
  - name: cylindrical
    joints: {thumb_proximal_flex: -0.1745, thumb_middle_flex: 0.0, index_proximal_flex: -0.1745, index_middle_flex: 0.0,
             middle_proximal_flex: -0.1745, middle_middle_flex: 0.0, ring_proximal_flex: -0.1745, ring_middle_flex: 0.0}
  - name: spherical
    joints: {index_abduction: 0.35, ring_abduction: -0.35,
             thumb_proximal_flex: -0.1745, thumb_middle_flex: 0.0, index_proximal_flex: -0.1745, index_middle_flex: 0.0,
             middle_proximal_flex: -0.1745, middle_middle_flex: 0.0, ring_proximal_flex: -0.1745, ring_middle_flex: 0.0}
  - name: tripod
    joints: {index_abduction: -0.10, ring_abduction: 0.10,
             thumb_proximal_flex: -0.1745, thumb_middle_flex: 0.0, index_proximal_flex: -0.1745, index_middle_flex: 0.0,
             middle_proximal_flex: -0.1745, middle_middle_flex: 0.0, ring_proximal_flex: -0.1745, ring_middle_flex: 0.0}
  - name: pinch
    joints: {thumb_proximal_flex: 0.07, thumb_middle_flex: 0.07, index_proximal_flex: 0.07, index_middle_flex: 0.07,
             middle_proximal_flex: 0.07, middle_middle_flex: 0.07, ring_proximal_flex: 0.07, ring_middle_flex: 0.07}
  - name: wide
    joints: {thumb_proximal_flex: -0.9599, thumb_middle_flex: 0.4800, index_proximal_flex: -0.9599, index_middle_flex: 0.4800,
             middle_proximal_flex: -0.9599, middle_middle_flex: 0.4800, ring_proximal_flex: -0.9599, ring_middle_flex: 0.4800}
