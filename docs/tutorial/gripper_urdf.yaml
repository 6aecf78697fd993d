# The tutorial's gripper (docs/tutorial.md) read from gripper.urdf: the joints, their origins,
# limits and velocity limits and the link collision shapes come from the URDF.
name: gripper_urdf
description: the tutorial's gripper from its URDF turns a ball about the vertical

parameters:
  r_ball: 0.035         # ball radius (m)
  r_tip: 0.01           # fingertip sphere radius (m), as in the URDF
  a_index: 110*pi/180   # azimuth of the index finger's base, as in the URDF (rad)
  bend1: 20*pi/180      # nominal flexion of joint 1 (rad), the grasp's posture guess
  bend2: 50*pi/180      # nominal flexion of joint 2 (rad)
  pad: bend1 + bend2    # the fingertip frame turned back by this about y (rad)
  H: 0.05*cos(bend1) + 0.04*cos(bend1 + bend2)   # the ball centre's height (m)
  angle: pi/3           # how far to turn the ball (rad)
  rate: 0.5             # the ball's angular speed (rad/s)
  mu: 1.0               # friction coefficient

object:
  surface: {type: sphere, radius: r_ball}
  patch: {u: [-pi/4, pi/4], v: [-.inf, .inf]}
  collision:
    - {type: sphere, radius: r_ball}

hand:
  urdf: gripper.urdf
  palm_link: palm
  fingers:
    - name: thumb
      base_link: palm
      tip_link: thumb_tip
      tip: &tip {quaternion: [cos(pad/2), 0, -sin(pad/2), 0]}
      tip_surface: &tip_surface {type: sphere, radius: r_tip}
      tip_patch: &tip_patch {u: [-pi/3, pi/3], v: [-pi/2, pi/2]}
    - {name: index, base_link: palm, tip_link: index_tip,
       tip: *tip, tip_surface: *tip_surface, tip_patch: *tip_patch}
    - {name: middle, base_link: palm, tip_link: middle_tip,
       tip: *tip, tip_surface: *tip_surface, tip_patch: *tip_patch}

grasp:
  object_pose: {position: [0, 0, H], quaternion: [1, 0, 0, 0]}
  contact_type: point_with_friction
  holding_contact_type: soft_finger
  fingers:
    thumb: {u_o: [0, 0], joints: [0, bend1, bend2]}
    index: {u_o: [0, -a_index], joints: [0, bend1, bend2]}
    middle: {u_o: [0, a_index], joints: [0, bend1, bend2]}

friction: {mu: mu, torsional_mu: 0.003, characteristic_length: r_ball}

goal:
  rotate: {axis: [0, 0, 1], angle: angle, rate: rate}

planner: {seed: 0, time_limit: 120}
