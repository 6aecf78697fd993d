# An Allegro-like four-finger hand, read from its URDF (hands/allegro_like.urdf, written by
# scripts/make_hand.py: the Allegro Hand v4's link lengths, sections and joint limits; convex
# mesh links, a box palm, sphere fingertips), turns a ball about the palm's y axis by finger
# gaiting: velocity segments with the four fingertips rolling, hyperspace jumps of one finger
# while the other three hold the ball as soft fingers.
#
# Frames (the URDF's palm frame P): origin at the centre of the palm's front face, x out of
# the palm, z along the fingers, y towards the index finger. Index, middle and ring fingers
# stand on the palm's top edge, the opposed thumb on its bottom edge; each has a base joint
# about its own length axis (with the finger bent, it swings the tip sideways) and three
# flexion joints (positive curls towards +x). Units SI (m, rad, s); quaternions (w, x, y, z).
#
# The grasp: the ball (radius r_ball) in front of the palm's centre, at x = h. The middle
# fingertip presses on its top, the thumb on its bottom, the index and ring fingertips on its
# upper flanks (+y and -y). The ball turns about the palm's y axis through its centre, so the
# middle finger and the thumb roll it forwards and backwards with their flexion joints, while
# the index and ring fingers, near the axis, mostly turn on their contacts. Any three of the
# four hold the ball (form closure with mu = 1), so each finger can be released in turn.
#
# The ball's frame: its z along the palm's y (the turn's axis: the contacts of the middle
# finger and the thumb move in longitude, which is unbounded), its x along the palm's z (up).
# On the sphere f(u, v) = r (cos u cos v, -cos u sin v, sin u): the top of the ball is
# u = v = 0, the bottom v = pi, the index and ring contacts at latitude +-lat_side.
#
# Each finger's initial contact is given as the object point to touch (`point`, in the
# ball's frame) with a joint guess; the loader solves the joints, the fingertip point and
# psi (least squares on the closure, within the joint limits and the fingertip patch).
#
# Fingertip frames (`tip`, in the tip link's frame, the fingertip sphere's centre): turned so
# that at the nominal posture x points from the tip's centre to its contact (u_f = v_f = 0)
# and z is perpendicular to the contact normal and to the direction the contact rolls in,
# so that rolling moves the contact in longitude v and the sphere coordinates' poles stay
# away. The tip patches reach 1.3 rad along the rolling direction each way, less where that
# would take a contact more than 98 deg from the fingertip's own axis (the distal link stays
# off the ball), and 0.6 rad from the tip's equator in latitude.
name: urdf_hand_ball
description: Allegro-like four-finger URDF hand turns a ball about the palm's y axis

parameters:
  r_ball: 0.045         # ball radius (m)
  r_tip: 0.012          # fingertip sphere radius (m), as in the URDF
  h: 0.085              # the ball's centre in front of the palm (m)
  lat_side: 1.0         # latitude of the index and ring contacts on the ball (rad, 57 deg)
  rate: 0.5             # the ball's angular speed (rad/s)
  turns: 1              # how far to turn the ball, in full turns

object:
  surface: {type: sphere, radius: r_ball}
  patch: {u: [-1.3, 1.3], v: [-.inf, .inf]}
  collision:
    - {type: sphere, radius: r_ball}

hand:
  urdf: hands/allegro_like.urdf
  fingers:
    - name: index
      base_link: palm
      tip_link: index_tip
      tip: {quaternion: [0.349295655322, 0.722950673615, -0.589352834166, 0.089432128191]}
      tip_surface: &tip_surface {type: sphere, radius: r_tip}
      tip_patch: {u: [-0.6, 0.6], v: [-1.3, 0.39]}
    - name: middle
      base_link: palm
      tip_link: middle_tip
      tip: {quaternion: [0.634065860746, 0.634065860746, -0.312986396248, 0.312986396248]}
      tip_surface: *tip_surface
      tip_patch: {u: [-0.6, 0.6], v: [-1.3, 1.04]}
    - name: ring
      base_link: palm
      tip_link: ring_tip
      tip: {quaternion: [0.722945883321, 0.349264093877, -0.089470843421, 0.589371538755]}
      tip_surface: *tip_surface
      tip_patch: {u: [-0.6, 0.6], v: [-1.3, 0.39]}
    - name: thumb
      base_link: palm
      tip_link: thumb_tip
      tip: {quaternion: [0.603514431212, -0.603514282903, -0.368470281626, -0.368470478071]}
      tip_surface: *tip_surface
      tip_patch: {u: [-0.6, 0.6], v: [-1.235, 1.3]}

grasp:
  # the ball's frame: z along the palm's y, x along the palm's z: Rot(axis (1, 1, 1), -120 deg)
  object_pose: {position: [h, 0, 0], quaternion: [0.5, -0.5, -0.5, -0.5]}
  # Point contact with friction while all four fingers roll; the three that stay on during a
  # jump hold as soft fingers.
  contact_type: point_with_friction
  holding_contact_type: soft_finger
  fingers:
    index: {point: [r_ball*cos(lat_side), 0, r_ball*sin(lat_side)],
            joints: [0.0614, 0.8342, 1.2212, 0.6743]}
    middle: {point: [r_ball, 0, 0], joints: [0, 0.4869, 1.3585, 0.6425]}
    ring: {point: [r_ball*cos(lat_side), 0, -r_ball*sin(lat_side)],
           joints: [-0.0614, 0.8342, 1.2209, 0.6746]}
    # the thumb less curled than the middle finger: it curls as the ball's bottom turns
    # towards the palm
    thumb: {point: [-r_ball, 0, 0], joints: [0, 0.7273, 1.0143, 0.9255]}

friction:
  mu: 1.0                # rubber fingertips
  torsional_mu: 0.003    # m (a soft tip's contact disc of a few mm)
  characteristic_length: r_ball

goal:
  # about the palm's y axis through the ball's centre (the default centre: the object's)
  rotate: {axis: [0, 1, 0], angle: 2*pi*turns, rate: rate}

# joint_velocity_limits: from the URDF's <limit velocity> (3 rad/s)

planner: {seed: 0, time_limit: 5400 * turns}
