# The tutorial's hand (docs/tutorial.md): a thumb and two fingers, three revolute joints each
# (a yaw joint about the vertical, two flexion joints), spherical fingertips, turn a ball
# about the vertical. Palm frame P: origin at the palm's centre, z up out of the palm, x
# towards the thumb. Units SI (m, rad, s); quaternions (w, x, y, z).
name: gripper
description: a thumb and two fingers turn a ball about the vertical

parameters:
  r_ball: 0.035         # ball radius (m)
  r_tip: 0.01           # fingertip sphere radius (m)
  l1: 0.05              # proximal link: flexion joint 1 to flexion joint 2 (m)
  l2: 0.04              # distal link: flexion joint 2 to the fingertip centre (m)
  r_link: 0.006         # link capsule radius (m)
  a_index: 110*pi/180   # azimuth of the index finger's base on the palm (rad)
  bend1: 20*pi/180      # nominal flexion of joint 1, from the vertical (rad)
  bend2: 50*pi/180      # nominal flexion of joint 2, relative to joint 1 (rad)
  angle: pi/3           # how far to turn the ball (rad)
  rate: 0.5             # the ball's angular speed (rad/s)
  mu: 1.0               # friction coefficient, rubber on the ball
  # derived: where the bases and the ball must be for the nominal posture to touch the
  # ball's equator with the fingertip centre level with the ball's centre
  reach: l1*sin(bend1) + l2*sin(bend1 + bend2)   # tip centre inwards of its base (m)
  H: l1*cos(bend1) + l2*cos(bend1 + bend2)       # the ball centre's height (m)
  R_b: r_ball + r_tip + reach                    # base radius on the palm (m)
  pad: bend1 + bend2    # the fingertip frame turned back by this about y (rad)

object:
  surface: {type: sphere, radius: r_ball}
  patch: {u: [-pi/4, pi/4], v: [-.inf, .inf]}
  collision:
    - {type: sphere, radius: r_ball}

hand:
  fingers:
    - name: thumb
      # the base frame on the palm: x points inwards (towards the palm's z axis), z up
      base: {position: [R_b, 0, 0], quaternion: [0, 0, 0, 1]}   # turned by pi about z
      joints:
        - {name: thumb_yaw, type: revolute, axis: [0, 0, 1], limits: [-pi/3, pi/3]}
        - {name: thumb_mcp, type: revolute, axis: [0, 1, 0], limits: [-pi/6, pi/2]}
        - {name: thumb_pip, type: revolute, axis: [0, 1, 0], origin: {position: [0, 0, l1]},
           limits: [pi/12, 2*pi/3]}
      tip: &tip {position: [0, 0, l2], quaternion: [cos(pad/2), 0, -sin(pad/2), 0]}
      tip_surface: &tip_surface {type: sphere, radius: r_tip}
      tip_patch: &tip_patch {u: [-pi/3, pi/3], v: [-pi/2, pi/2]}
      collision: &collision
        - {type: sphere, radius: r_tip, attach: tip}
        - {type: capsule, radius: r_link, length: l1 - 4*r_link,
           pose: {position: [0, 0, l1/2]}, attach: 1}
        - {type: capsule, radius: r_link, length: l2 - r_tip - 3*r_link - 0.002,
           pose: {position: [0, 0, (l2 - r_tip + r_link - 0.002)/2]}, attach: 2}
    - name: index      # at azimuth a_index, its base turned by a_index + pi about z
      base: {position: [R_b*cos(a_index), R_b*sin(a_index), 0],
             quaternion: [cos((a_index + pi)/2), 0, 0, sin((a_index + pi)/2)]}
      joints:
        - {name: index_yaw, type: revolute, axis: [0, 0, 1], limits: [-pi/3, pi/3]}
        - {name: index_mcp, type: revolute, axis: [0, 1, 0], limits: [-pi/6, pi/2]}
        - {name: index_pip, type: revolute, axis: [0, 1, 0], origin: {position: [0, 0, l1]},
           limits: [pi/12, 2*pi/3]}
      tip: *tip
      tip_surface: *tip_surface
      tip_patch: *tip_patch
      collision: *collision
    - name: middle
      base: {position: [R_b*cos(-a_index), R_b*sin(-a_index), 0],
             quaternion: [cos((-a_index + pi)/2), 0, 0, sin((-a_index + pi)/2)]}
      joints:
        - {name: middle_yaw, type: revolute, axis: [0, 0, 1], limits: [-pi/3, pi/3]}
        - {name: middle_mcp, type: revolute, axis: [0, 1, 0], limits: [-pi/6, pi/2]}
        - {name: middle_pip, type: revolute, axis: [0, 1, 0], origin: {position: [0, 0, l1]},
           limits: [pi/12, 2*pi/3]}
      tip: *tip
      tip_surface: *tip_surface
      tip_patch: *tip_patch
      collision: *collision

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

joint_velocity_limits: 2.0

planner: {seed: 0, time_limit: 120}
