# problems/three_finger_ball.yaml with its hand read from three_finger_hand.urdf (the same
# fingers written as a URDF): the tests check that both give the same models and the same
# plan. Everything but the hand is that file's; the velocity limits come from the URDF.
name: three_finger_ball
description: Salisbury-style three-finger hand turns a ball a full turn about the vertical

parameters:
  r_ball: 0.03          # ball radius (m)
  r_tip: 0.01           # fingertip (hemisphere) radius (m)
  l1: 0.05              # proximal link: flexion joint 1 to flexion joint 2 (m)
  l2: 0.04              # distal link: flexion joint 2 to the fingertip centre (m)
  r_link: 0.005         # link capsule radius (m)
  phi1: 5*pi/9          # proximal link elevation from the outward radial, 100 deg
  phi2: 5*pi/6          # distal link elevation from the outward radial, 150 deg
  stagger: pi/18        # initial abduction of f1 (-stagger), f2 (0), f3 (+stagger), 10 deg
  rate: 0.5             # the ball's angular speed (rad/s)
  turns: 1              # how far to turn the ball, in full turns
  # derived geometry (see the header)
  R_b: r_ball + r_tip - l1*cos(phi1) - l2*cos(phi2)   # base joint radius on the palm (m)
  H: l1*sin(phi1) + l2*sin(phi2)                       # ball centre height (m)
  gamma: atan2(H, R_b)  # elevation of the abduction axis (base -> ball centre)
  theta1: phi1 - (pi/2 - gamma)   # nominal flexion 1: the links lie along their frame's z
  theta2: phi2 - phi1             # nominal flexion 2
  tip_pitch: pi/2 - phi2          # distal frame -> fingertip frame, about the flexion axis
  pip_min: pi/12        # the distal joint never straightens: 15 deg from the elbow singularity
  gap: 2*r_link         # link capsules stop this short of a joint (m)

object:
  # The ball's frame is the palm's, moved to the centre: its poles are on the vertical axis,
  # the contacts start on the equator (u = 0) and the turn about body z only moves them in
  # longitude v, which runs through the whole circle: v is unbounded (periodic), so the
  # contacts never meet the v = +-pi seam of the surface's own box.
  surface: {type: sphere, radius: r_ball}
  patch: {u: [-pi/4, pi/4], v: [-.inf, .inf]}
  collision:
    - {type: sphere, radius: r_ball}

hand:
  urdf: three_finger_hand.urdf
  fingers:
    - name: f1
      base_link: palm
      tip_link: f1_tip
      tip: &tip {quaternion: [cos(tip_pitch/2), 0, sin(tip_pitch/2), 0]}
      tip_surface: &tip_surface {type: sphere, radius: r_tip}
      tip_patch: &tip_patch {u: [-pi/4, pi/3], v: [-pi/6, pi/6]}
    - name: f2
      base_link: palm
      tip_link: f2_tip
      tip: *tip
      tip_surface: *tip_surface
      tip_patch: *tip_patch
    - name: f3
      base_link: palm
      tip_link: f3_tip
      tip: *tip
      tip_surface: *tip_surface
      tip_patch: *tip_patch

grasp:
  object_pose: {position: [0, 0, H], quaternion: [1, 0, 0, 0]}
  # Point contact with friction while all three fingers roll; the two fingers that stay on
  # during a jump hold as soft fingers.
  contact_type: point_with_friction
  holding_contact_type: soft_finger
  fingers:      # joint values given: the contact coordinates follow from closure
    f1: {joints: [-stagger, theta1, theta2]}
    f2: {joints: [0, theta1, theta2]}
    f3: {joints: [stagger, theta1, theta2]}

friction:
  # Two soft fingers 120 deg apart on the equator hold the ball only if the chord between
  # them lies in both friction cones: mu > tan(30 deg) = 0.577. Rubber tips: mu = 1.
  mu: 1.0
  torsional_mu: 0.003    # m (a soft tip's contact disc of a few mm)
  characteristic_length: r_ball

goal:
  rotate: {axis: [0, 0, 1], angle: 2*pi*turns, rate: rate}

planner: {seed: 0, time_limit: 1200 * turns}   # a safety net (s)
