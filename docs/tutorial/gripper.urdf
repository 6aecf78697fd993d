<?xml version="1.0"?>
<!-- The tutorial's gripper (docs/tutorial.md, docs/tutorial/gripper.yaml) as a URDF: the same
     joints, origins, limits and collision shapes, with that file's parameters evaluated
     (r_ball 0.035, r_tip 0.01, l1 0.05, l2 0.04, r_link 0.006, a_index 110 deg, bend1 20 deg,
     bend2 50 deg). Cylinders collide as capsules of the same length. -->
<robot name="gripper">
  <link name="palm"/>
  <joint name="thumb_yaw" type="revolute">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <origin xyz="0.09968871199771978 0.0 0" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" velocity="2.0" effort="1"/>
  </joint>
  <link name="thumb_base"/>
  <joint name="thumb_mcp" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_proximal"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5235987755982988" upper="1.5707963267948966" velocity="2.0" effort="1"/>
  </joint>
  <link name="thumb_proximal">
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.006" length="0.026000000000000002"/></geometry>
    </collision>
  </link>
  <joint name="thumb_pip" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_distal"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2617993877991494" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="thumb_distal">
    <collision>
      <origin xyz="0 0 0.016999999999999998"/>
      <geometry><cylinder radius="0.006" length="0.009999999999999997"/></geometry>
    </collision>
  </link>
  <joint name="thumb_tip_joint" type="fixed">
    <parent link="thumb_distal"/>
    <child link="thumb_tip"/>
    <origin xyz="0 0 0.04"/>
  </joint>
  <link name="thumb_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="index_yaw" type="revolute">
    <parent link="palm"/>
    <child link="index_base"/>
    <origin xyz="-0.03409554756541143 0.09367674703990893 0" rpy="0 0 5.061454830783555"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" velocity="2.0" effort="1"/>
  </joint>
  <link name="index_base"/>
  <joint name="index_mcp" type="revolute">
    <parent link="index_base"/>
    <child link="index_proximal"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5235987755982988" upper="1.5707963267948966" velocity="2.0" effort="1"/>
  </joint>
  <link name="index_proximal">
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.006" length="0.026000000000000002"/></geometry>
    </collision>
  </link>
  <joint name="index_pip" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_distal"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2617993877991494" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="index_distal">
    <collision>
      <origin xyz="0 0 0.016999999999999998"/>
      <geometry><cylinder radius="0.006" length="0.009999999999999997"/></geometry>
    </collision>
  </link>
  <joint name="index_tip_joint" type="fixed">
    <parent link="index_distal"/>
    <child link="index_tip"/>
    <origin xyz="0 0 0.04"/>
  </joint>
  <link name="index_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="middle_yaw" type="revolute">
    <parent link="palm"/>
    <child link="middle_base"/>
    <origin xyz="-0.03409554756541143 -0.09367674703990893 0" rpy="0 0 1.2217304763960306"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" velocity="2.0" effort="1"/>
  </joint>
  <link name="middle_base"/>
  <joint name="middle_mcp" type="revolute">
    <parent link="middle_base"/>
    <child link="middle_proximal"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5235987755982988" upper="1.5707963267948966" velocity="2.0" effort="1"/>
  </joint>
  <link name="middle_proximal">
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.006" length="0.026000000000000002"/></geometry>
    </collision>
  </link>
  <joint name="middle_pip" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_distal"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.2617993877991494" upper="2.0943951023931953" velocity="2.0" effort="1"/>
  </joint>
  <link name="middle_distal">
    <collision>
      <origin xyz="0 0 0.016999999999999998"/>
      <geometry><cylinder radius="0.006" length="0.009999999999999997"/></geometry>
    </collision>
  </link>
  <joint name="middle_tip_joint" type="fixed">
    <parent link="middle_distal"/>
    <child link="middle_tip"/>
    <origin xyz="0 0 0.04"/>
  </joint>
  <link name="middle_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
</robot>
