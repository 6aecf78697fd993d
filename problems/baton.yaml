# The baton of Montana, "The Kinematics of Multi-Fingered Manipulation", Section 3.5: three
# Cartesian fingers with cylindrical fingertips turn a cylinder (the baton) about its middle.
# Geometry as reconstructed in correction 9 and built by models/examples.py.
#
# Frames: palm x to the right, y out of the page, z down (Fig. 9). The palm origin is the
# object centre at configuration (a). Units SI (m, rad, s); quaternions (w, x, y, z).
# Contact coordinates per finger: [u_o1, u_o2, u_f1, u_f2, psi] (object first, correction B);
# on a cylinder u is axial and v the arc length (eq. 51, right-handed: correction 8).
name: baton
description: Montana 1995, Section 3.5 (the baton), configuration (a) of eqs. 53-56

parameters:
  r_o: 0.01        # object radius (m)
  r_f: 0.008       # fingertip radius (m)
  h: 0.1           # object length (m)
  omega: 1.0       # omega_0, the object's angular speed (rad/s)
  half_turns: 1    # how far to turn the baton, in half turns

object:
  # The object's body z is its axis, along palm +x (see grasp.object_pose).
  surface: {type: cylinder, radius: r_o, height: h}
  # Along the axis inside the baton; around it unbounded: v is periodic (period 2 pi r_o), and
  # contact 1 at (a) sits at v = pi r_o, the edge of the surface's own box (correction 8).
  patch: {u: [-h/2, h/2], v: [-.inf, .inf]}
  collision:
    - {type: capsule, radius: r_o, length: h}    # along the body z, the axis

hand:
  # Each finger: prismatic joints along palm x, y, z, then a fixed fingertip orientation
  # whose body z is palm +y (out of the page) and whose body x, the centre of the legal
  # half-cylinder, is 120 deg from the others: (1/2, 0, -sqrt3/2), (-1, 0, 0),
  # (1/2, 0, sqrt3/2). The tip rotation has the columns (body x, body z x body x, body z),
  # i.e. Rot(palm y, alpha) Rot(palm x, -pi/2) with alpha = pi/3, pi, -pi/3:
  # q = sqrt(1/2) (cos(alpha/2), -cos(alpha/2), sin(alpha/2), sin(alpha/2)).
  # Joint limits (+-0.1 m) are our choice: generous, the paper gives none.
  fingers:
    - name: f1
      joints:
        - {name: f1_x, type: prismatic, axis: [1, 0, 0], limits: [-0.1, 0.1]}
        - {name: f1_y, type: prismatic, axis: [0, 1, 0], limits: [-0.1, 0.1]}
        - {name: f1_z, type: prismatic, axis: [0, 0, 1], limits: [-0.1, 0.1]}
      tip: {quaternion: [sqrt(3/8), -sqrt(3/8), sqrt(1/8), sqrt(1/8)]}
      tip_surface: &tip_surface {type: cylinder, radius: r_f, height: 2*r_f}
      # The legal half-cylinder: |v| <= pi r_f / 2 around body x (correction 9).
      tip_patch: &tip_patch {u: [-r_f, r_f], v: [-pi*r_f/2, pi*r_f/2]}
      collision: &tip_collision
        - {type: capsule, radius: r_f, length: 2*r_f, attach: tip}   # along the body z
    - name: f2
      joints:
        - {name: f2_x, type: prismatic, axis: [1, 0, 0], limits: [-0.1, 0.1]}
        - {name: f2_y, type: prismatic, axis: [0, 1, 0], limits: [-0.1, 0.1]}
        - {name: f2_z, type: prismatic, axis: [0, 0, 1], limits: [-0.1, 0.1]}
      tip: {quaternion: [0, 0, sqrt(1/2), sqrt(1/2)]}
      tip_surface: *tip_surface
      tip_patch: *tip_patch
      collision: *tip_collision
    - name: f3
      joints:
        - {name: f3_x, type: prismatic, axis: [1, 0, 0], limits: [-0.1, 0.1]}
        - {name: f3_y, type: prismatic, axis: [0, 1, 0], limits: [-0.1, 0.1]}
        - {name: f3_z, type: prismatic, axis: [0, 0, 1], limits: [-0.1, 0.1]}
      tip: {quaternion: [sqrt(3/8), -sqrt(3/8), -sqrt(1/8), -sqrt(1/8)]}
      tip_surface: *tip_surface
      tip_patch: *tip_patch
      collision: *tip_collision

grasp:
  # Object axes in the palm: x_o = (0, 0, -1) (side v = 0 faces up), y_o = (0, 1, 0),
  # z_o = (1, 0, 0) (the axis, to the right): Rot(palm y, pi/2).
  object_pose: {position: [0, 0, 0], quaternion: [sqrt(1/2), 0, sqrt(1/2), 0]}
  # Point contact with friction while all three fingers roll; the two fingers that stay on
  # during a jump hold as soft fingers (correction 16).
  contact_type: point_with_friction
  holding_contact_type: soft_finger
  fingers:      # eqs. 53-55, psi from eq. 56; the joints follow from closure
    f1: {contact: [-pi*r_f/6, pi*r_o, 0, -pi*r_f/6, -pi/2]}
    f2: {contact: [pi*r_f/2, 0, 0, -pi*r_f/2, pi/2]}
    f3: {contact: [-pi*r_f/6, 0, 0, pi*r_f/6, pi/2]}

friction:
  # Our choice: the paper gives no friction coefficients.
  mu: 0.5
  torsional_mu: 0.001    # m
  characteristic_length: r_o

goal:
  # Clockwise in Fig. 9 (y out of the page) is negative about palm +y (correction 9).
  rotate: {axis: [0, 1, 0], angle: -pi*half_turns, rate: omega}

joint_velocity_limits: 1.0   # m/s, every joint (our choice)

# Bodies that do not touch by intent keep this apart (m): 0.1 mm for the paper's fingertips,
# in proportion for others, since at (a) the tips of fingers 2 and 3 are only
# (2 pi/3 - 2) r_f = 0.094 r_f apart.
clearance: r_f/80

planner: {seed: 0, time_limit: 60 * half_turns}   # a safety net (s): budgets are counts
