# A test task (not bundled): the hand of problems/three_finger_ball.yaml (see that file for the
# geometry) turns an oblate spheroid (a flattened ball, semi-axes a = b = r_ball, c = 0.7 r_ball,
# its symmetry axis vertical) a full turn about the vertical by finger gaiting. On a spheroid the
# contact equations see two different curvatures at the equator (1/a along it, a/c^2 across it),
# unlike the ball's one. Collision: the spheroid's own mesh (collision: surface).
name: three_finger_spheroid
description: the three-finger hand turns an oblate spheroid a full turn about the vertical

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
  surface: {type: ellipsoid, a: r_ball, b: r_ball, c: 0.7*r_ball}
  patch: {u: [-pi/4, pi/4], v: [-.inf, .inf]}
  collision: surface    # a mesh of the spheroid itself

hand:
  # Finger i's base frame: at R_b (cos alpha_i, sin alpha_i, 0); x along the abduction axis
  # (towards the ball centre, elevation gamma), y = -(tangential, counterclockwise), z = x X y
  # (up and outwards). Its rotation is Rot(palm z, alpha_i + pi) Rot(y, -gamma), i.e. with
  # A = alpha_i + pi: q = (cos(A/2) cos(gamma/2), sin(A/2) sin(gamma/2),
  #                        -cos(A/2) sin(gamma/2), sin(A/2) cos(gamma/2)).
  # The distal flexion stops at pip_min > 0: a straight finger is the elbow singularity of
  # velocity control (the contact point's Jacobian loses rank) and cannot lift off the ball.
  # Joint 0 about x (abduction; positive moves the tip counterclockwise, with the ball),
  # joints 1 and 2 about y (flexion; positive curls the finger towards the palm axis). At
  # zero flexion the links point along z of their frames, perpendicular to the abduction axis.
  # Fingertip frame (on the distal frame, at l2 along z): turned by tip_pitch about y so that
  # in the nominal posture its x is the inward horizontal (the contact, u_f = v_f = 0) and its
  # z is vertical: the ball's turn moves the contact on the tip in longitude, abduction and
  # flexion in latitude; the tip poles (up, down) stay away.
  # The hemisphere's own pole is the distal link's direction: latitude phi2 - pi/2 (30 deg up)
  # at v = 0. The legal patch, a latitude/longitude box, lies inside that hemisphere (every
  # corner within 81 deg of the pole). The gait moves the contact mostly in tip latitude
  # (down the tip as the finger follows the ball), hardly in longitude: the box is long in u.
  # Below u = -pi/4 the finger nears its stretched-out (elbow) singularity, where the joint
  # rates of velocity control grow without bound.
  # Collision: a capsule per link that stops `gap` short of each joint and 2 mm short of the
  # fingertip sphere (same-finger bodies must keep the clearance too), a sphere for the tip.
  fingers:
    - name: f1
      base:
        position: [R_b, 0, 0]
        quaternion: [cos(pi/2)*cos(gamma/2), sin(pi/2)*sin(gamma/2),
                     -cos(pi/2)*sin(gamma/2), sin(pi/2)*cos(gamma/2)]
      joints:
        - {name: f1_abd, type: revolute, axis: [1, 0, 0], limits: [-pi/2, pi/2]}
        - {name: f1_mcp, type: revolute, axis: [0, 1, 0], limits: [-pi/2, 2*pi/3]}
        - {name: f1_pip, type: revolute, axis: [0, 1, 0], origin: {position: [0, 0, l1]},
           limits: [pip_min, 2*pi/3]}
      tip: &tip {position: [0, 0, l2], quaternion: [cos(tip_pitch/2), 0, sin(tip_pitch/2), 0]}
      tip_surface: &tip_surface {type: sphere, radius: r_tip}
      tip_patch: &tip_patch {u: [-pi/4, pi/3], v: [-pi/6, pi/6]}
      collision: &collision
        - {type: sphere, radius: r_tip, attach: tip}
        - {type: capsule, radius: r_link, length: l1 - 2*gap,
           pose: {position: [0, 0, l1/2]}, attach: 1}     # proximal link
        - {type: capsule, radius: r_link, length: l2 - gap - r_tip - r_link - 0.002,
           pose: {position: [0, 0, (gap + l2 - r_tip - r_link - 0.002)/2]}, attach: 2}
    - name: f2
      base:
        position: [R_b*cos(2*pi/3), R_b*sin(2*pi/3), 0]
        quaternion: [cos(5*pi/6)*cos(gamma/2), sin(5*pi/6)*sin(gamma/2),
                     -cos(5*pi/6)*sin(gamma/2), sin(5*pi/6)*cos(gamma/2)]
      joints:
        - {name: f2_abd, type: revolute, axis: [1, 0, 0], limits: [-pi/2, pi/2]}
        - {name: f2_mcp, type: revolute, axis: [0, 1, 0], limits: [-pi/2, 2*pi/3]}
        - {name: f2_pip, type: revolute, axis: [0, 1, 0], origin: {position: [0, 0, l1]},
           limits: [pip_min, 2*pi/3]}
      tip: *tip
      tip_surface: *tip_surface
      tip_patch: *tip_patch
      collision: *collision
    - name: f3
      base:
        position: [R_b*cos(-2*pi/3), R_b*sin(-2*pi/3), 0]
        quaternion: [cos(pi/6)*cos(gamma/2), sin(pi/6)*sin(gamma/2),
                     -cos(pi/6)*sin(gamma/2), sin(pi/6)*cos(gamma/2)]
      joints:
        - {name: f3_abd, type: revolute, axis: [1, 0, 0], limits: [-pi/2, pi/2]}
        - {name: f3_mcp, type: revolute, axis: [0, 1, 0], limits: [-pi/2, 2*pi/3]}
        - {name: f3_pip, type: revolute, axis: [0, 1, 0], origin: {position: [0, 0, l1]},
           limits: [pip_min, 2*pi/3]}
      tip: *tip
      tip_surface: *tip_surface
      tip_patch: *tip_patch
      collision: *collision

grasp:
  object_pose: {position: [0, 0, H], quaternion: [1, 0, 0, 0]}
  # Point contact with friction while all three fingers roll; the two fingers that stay on
  # during a jump hold as soft fingers.
  contact_type: point_with_friction
  holding_contact_type: soft_finger
  # f2 at zero abduction touches the equator (the tip centre is r_ball + r_tip from the
  # centre, level with it). Abduction keeps the tip on a sphere about the centre, which the
  # spheroid's surface leaves off the equator: f1 and f3 are given the object points to touch
  # instead (on the equator, at the longitudes the ball's grasp has), their staggered joints as
  # the posture to stay near; the loader solves their joints and contacts.
  fingers:
    f1: {u_o: [0, 0.1112], joints: [-stagger, theta1, theta2]}
    f2: {joints: [0, theta1, theta2]}
    f3: {u_o: [0, 1.9832], joints: [stagger, theta1, theta2]}

friction:
  # Two soft fingers 120 deg apart on the equator hold the ball only if the chord between
  # them lies in both friction cones: mu > tan(30 deg) = 0.577. Rubber tips: mu = 1.
  mu: 1.0
  torsional_mu: 0.003    # m (a soft tip's contact disc of a few mm)
  characteristic_length: r_ball

goal:
  rotate: {axis: [0, 0, 1], angle: 2*pi*turns, rate: rate}

joint_velocity_limits: 2.0   # rad/s, every joint

planner: {seed: 0, time_limit: 1200 * turns}   # a safety net (s)
