<?xml version="1.0"?>
<!-- The hand of problems/three_finger_ball.yaml written as a URDF (tests: the same models
     and the same plan). Numbers are that file's parameters, evaluated: r_ball 0.03,
     r_tip 0.01, l1 0.05, l2 0.04, r_link 0.005, phi1 100 deg, phi2 150 deg; the base poses
     are the file's base quaternions as roll-pitch-yaw. -->
<robot name="three_finger_hand">
  <link name="palm"/>
  <joint name="f1_abd" type="revolute">
    <parent link="palm"/>
    <child link="f1_link0"/>
    <origin xyz="0.08332342503472406 0 0" rpy="0 -0.6933498593152786 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="2.0" effort="1"/>
  </joint>
  <link name="f1_link0"/>
  <joint name="f1_mcp" type="revolute">
    <parent link="f1_link0"/>
    <child link="f1_link1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="f1_link1">
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.005" length="0.030000000000000002"/></geometry>
    </collision>
  </link>
  <joint name="f1_pip" type="revolute">
    <parent link="f1_link1"/>
    <child link="f1_link2"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2617993877991494" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="f1_link2">
    <collision>
      <origin xyz="0 0 0.0165"/>
      <geometry><cylinder radius="0.005" length="0.012999999999999996"/></geometry>
    </collision>
  </link>
  <joint name="f1_tip_joint" type="fixed">
    <parent link="f1_link2"/>
    <child link="f1_tip"/>
    <origin xyz="0 0 0.04"/>
  </joint>
  <link name="f1_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="f2_abd" type="revolute">
    <parent link="palm"/>
    <child link="f2_link0"/>
    <origin xyz="-0.04166171251736201 0.07216020281039931 0.0" rpy="0.0 -0.6933498593152785 -1.0471975511965976"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="2.0" effort="1"/>
  </joint>
  <link name="f2_link0"/>
  <joint name="f2_mcp" type="revolute">
    <parent link="f2_link0"/>
    <child link="f2_link1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="f2_link1">
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.005" length="0.030000000000000002"/></geometry>
    </collision>
  </link>
  <joint name="f2_pip" type="revolute">
    <parent link="f2_link1"/>
    <child link="f2_link2"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2617993877991494" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="f2_link2">
    <collision>
      <origin xyz="0 0 0.0165"/>
      <geometry><cylinder radius="0.005" length="0.012999999999999996"/></geometry>
    </collision>
  </link>
  <joint name="f2_tip_joint" type="fixed">
    <parent link="f2_link2"/>
    <child link="f2_tip"/>
    <origin xyz="0 0 0.04"/>
  </joint>
  <link name="f2_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="f3_abd" type="revolute">
    <parent link="palm"/>
    <child link="f3_link0"/>
    <origin xyz="-0.04166171251736201 -0.07216020281039931 0.0" rpy="0.0 -0.6933498593152785 1.0471975511965976"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="2.0" effort="1"/>
  </joint>
  <link name="f3_link0"/>
  <joint name="f3_mcp" type="revolute">
    <parent link="f3_link0"/>
    <child link="f3_link1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="f3_link1">
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.005" length="0.030000000000000002"/></geometry>
    </collision>
  </link>
  <joint name="f3_pip" type="revolute">
    <parent link="f3_link1"/>
    <child link="f3_link2"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2617993877991494" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="f3_link2">
    <collision>
      <origin xyz="0 0 0.0165"/>
      <geometry><cylinder radius="0.005" length="0.012999999999999996"/></geometry>
    </collision>
  </link>
  <joint name="f3_tip_joint" type="fixed">
    <parent link="f3_link2"/>
    <child link="f3_tip"/>
    <origin xyz="0 0 0.04"/>
  </joint>
  <link name="f3_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
</robot>
