# Example 3 of Montana, "The Kinematics of Multi-Fingered Manipulation" (eq. 41): a planar
# two-finger manipulator with flat pads holding a sphere. Figure 8 is missing from the text;
# this is the reconstruction of correction 17, as built by tests/systems.py::example3_system.
#
# UNITS: the paper's dimensionless lengths (l1 = 6, l2 = 3, base offset 2, radius 2), NOT
# metres; angles in radians. Everything that is a length below (friction.torsional_mu, the
# collision shapes) is in the same unit.
#
# Frames: palm x to the right, y INTO the page, z up. Finger i is
# Trans(base) Rot(a, theta1) Trans(0, 0, l1) Rot(a, theta2) Trans(0, 0, l2), with the
# mirrored axes a = -y (finger 1) and a = +y (finger 2); link 1 leans 30 deg outwards and
# link 2 comes back horizontally, so the pads lie in x = -2 and x = +2 and face each other.
name: planar_sphere
description: Montana 1995, Example 3 (eq. 41), reconstructed in correction 17

parameters:
  l1: 6                            # link 1, joint 1 to joint 2
  l2: 3                            # link 2, joint 2 to the pad plane
  base_x: 2                        # the bases sit at (-base_x, 0, 0) and (+base_x, 0, 0)
  theta1: pi/6                     # 30 deg
  theta2: -(pi/2 + theta1)         # -120 deg: link 2 horizontal, the pads vertical
  radius: base_x + l1*sin(theta1) - l2    # = 2: the sphere touches both pads
  height: l1*cos(theta1)           # = 3 sqrt(3): the pads' centres, and the sphere's

object:
  surface: {type: sphere, radius: radius}
  # No patch: the whole latitude/longitude box U = (-pi/2, pi/2) x (-pi, pi).
  collision:
    - {type: sphere, radius: radius}

hand:
  # Collision shapes are our choice (the paper gives none): each pad a plate of thickness
  # 0.2 behind its plane, each link a capsule of radius 0.3 that stops 0.8 short of the joints
  # (the two links of a finger meet at 120 deg there and must keep the clearance: they are no
  # intended contact).
  fingers:
    - name: f1
      base: {position: [-base_x, 0, 0]}
      joints:
        - {name: f1_1, type: revolute, axis: [0, -1, 0], limits: [-pi, pi]}
        - {name: f1_2, type: revolute, axis: [0, -1, 0], origin: {position: [0, 0, l1]},
           limits: [-pi, pi]}
      tip: {position: [0, 0, l2]}
      tip_surface: &pad {type: plane, u_range: [-1, 1], v_range: [-1, 1]}    # faces body +z
      collision: &finger_collision
        - {type: box, extents: [2, 2, 0.2], pose: {position: [0, 0, -0.1]}, attach: tip}
        - {type: capsule, radius: 0.3, length: l1 - 1.6, pose: {position: [0, 0, l1/2]},
           attach: 0}     # link 1 (the frame after joint 0), z in [0.8, l1 - 0.8]
        - {type: capsule, radius: 0.3, length: l2 - 1.5, pose: {position: [0, 0, l2/2 + 0.05]},
           attach: 1}     # link 2 (after joint 1), z in [0.8, l2 - 0.7], 0.2 short of the plate
    - name: f2
      base: {position: [base_x, 0, 0]}
      joints:
        - {name: f2_1, type: revolute, axis: [0, 1, 0], limits: [-pi, pi]}
        - {name: f2_2, type: revolute, axis: [0, 1, 0], origin: {position: [0, 0, l1]},
           limits: [-pi, pi]}
      tip: {position: [0, 0, l2]}
      tip_surface: *pad
      collision: *finger_collision

grasp:
  # The sphere's frame is turned by 90 deg about palm z so that both contacts lie inside its
  # longitude patch (-pi, pi) (at v = -pi/2 and +pi/2), as tests/systems.py does.
  object_pose: {position: [0, 0, height], quaternion: [sqrt(1/2), 0, 0, sqrt(1/2)]}
  contact_type: soft_finger
  holding_contact_type: soft_finger
  fingers:      # joint values given: the contact coordinates follow from closure
    f1: {joints: [theta1, theta2]}
    f2: {joints: [theta1, theta2]}

friction:
  # Our choice: the paper gives none.
  mu: 0.5
  torsional_mu: 0.1          # paper length units
  characteristic_length: radius

goal:
  # Our choice (Example 3 has no task): lift the sphere by 0.5 without turning it.
  pose: {position: [0, 0, height + 0.5], quaternion: [sqrt(1/2), 0, 0, sqrt(1/2)],
         linear_rate: 0.25}      # paper length units per second

joint_velocity_limits: 1.0   # rad/s, every joint (our choice)

planner: {seed: 0, time_limit: 60}   # a safety net (s)
