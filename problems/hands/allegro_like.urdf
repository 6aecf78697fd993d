<?xml version="1.0"?>
<!-- An Allegro-like four-finger hand for hyperjump, written by scripts/make_hand.py
     (see its docstring): the Allegro Hand v4's link lengths, cross-sections and joint
     limits; index, middle and ring fingers on the palm's top edge, an opposed thumb on
     its bottom edge. Palm frame: origin at the centre of the palm's front face, x out
     of the palm, z along the fingers, y towards the index finger. Collision: a box
     for the palm, convex meshes (meshes/*.stl) for the links, spheres for the tips. -->
<robot name="allegro_like_hand">
  <link name="palm">
    <collision>
      <origin xyz="-0.0204 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0408 0.113 0.095"/></geometry>
    </collision>
  </link>
  <!-- index: base joint about its length axis, three flexion joints -->
  <joint name="index_j0" type="revolute">
    <parent link="palm"/>
    <child link="index_base"/>
    <origin xyz="-0.0111 0.0435 0.0475" rpy="-0.0873 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" velocity="3" effort="0.7"/>
  </joint>
  <link name="index_base">
    <collision>
      <geometry><mesh filename="meshes/finger_base.stl"/></geometry>
    </collision>
  </link>
  <joint name="index_j1" type="revolute">
    <parent link="index_base"/>
    <child link="index_proximal"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" velocity="3" effort="0.7"/>
  </joint>
  <link name="index_proximal">
    <collision>
      <geometry><mesh filename="meshes/finger_proximal.stl"/></geometry>
    </collision>
  </link>
  <joint name="index_j2" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_medial"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" velocity="3" effort="0.7"/>
  </joint>
  <link name="index_medial">
    <collision>
      <geometry><mesh filename="meshes/finger_medial.stl"/></geometry>
    </collision>
  </link>
  <joint name="index_j3" type="revolute">
    <parent link="index_medial"/>
    <child link="index_distal"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" velocity="3" effort="0.7"/>
  </joint>
  <link name="index_distal">
    <collision>
      <geometry><mesh filename="meshes/finger_distal.stl"/></geometry>
    </collision>
  </link>
  <joint name="index_tip_joint" type="fixed">
    <parent link="index_distal"/>
    <child link="index_tip"/>
    <origin xyz="0 0 0.0557" rpy="0 0 0"/>
  </joint>
  <link name="index_tip">
    <collision><geometry><sphere radius="0.012"/></geometry></collision>
  </link>
  <!-- middle: base joint about its length axis, three flexion joints -->
  <joint name="middle_j0" type="revolute">
    <parent link="palm"/>
    <child link="middle_base"/>
    <origin xyz="-0.0111 0 0.0475" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" velocity="3" effort="0.7"/>
  </joint>
  <link name="middle_base">
    <collision>
      <geometry><mesh filename="meshes/finger_base.stl"/></geometry>
    </collision>
  </link>
  <joint name="middle_j1" type="revolute">
    <parent link="middle_base"/>
    <child link="middle_proximal"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" velocity="3" effort="0.7"/>
  </joint>
  <link name="middle_proximal">
    <collision>
      <geometry><mesh filename="meshes/finger_proximal.stl"/></geometry>
    </collision>
  </link>
  <joint name="middle_j2" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_medial"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" velocity="3" effort="0.7"/>
  </joint>
  <link name="middle_medial">
    <collision>
      <geometry><mesh filename="meshes/finger_medial.stl"/></geometry>
    </collision>
  </link>
  <joint name="middle_j3" type="revolute">
    <parent link="middle_medial"/>
    <child link="middle_distal"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" velocity="3" effort="0.7"/>
  </joint>
  <link name="middle_distal">
    <collision>
      <geometry><mesh filename="meshes/finger_distal.stl"/></geometry>
    </collision>
  </link>
  <joint name="middle_tip_joint" type="fixed">
    <parent link="middle_distal"/>
    <child link="middle_tip"/>
    <origin xyz="0 0 0.0557" rpy="0 0 0"/>
  </joint>
  <link name="middle_tip">
    <collision><geometry><sphere radius="0.012"/></geometry></collision>
  </link>
  <!-- ring: base joint about its length axis, three flexion joints -->
  <joint name="ring_j0" type="revolute">
    <parent link="palm"/>
    <child link="ring_base"/>
    <origin xyz="-0.0111 -0.0435 0.0475" rpy="0.0873 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" velocity="3" effort="0.7"/>
  </joint>
  <link name="ring_base">
    <collision>
      <geometry><mesh filename="meshes/finger_base.stl"/></geometry>
    </collision>
  </link>
  <joint name="ring_j1" type="revolute">
    <parent link="ring_base"/>
    <child link="ring_proximal"/>
    <origin xyz="0 0 0.0164" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" velocity="3" effort="0.7"/>
  </joint>
  <link name="ring_proximal">
    <collision>
      <geometry><mesh filename="meshes/finger_proximal.stl"/></geometry>
    </collision>
  </link>
  <joint name="ring_j2" type="revolute">
    <parent link="ring_proximal"/>
    <child link="ring_medial"/>
    <origin xyz="0 0 0.054" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" velocity="3" effort="0.7"/>
  </joint>
  <link name="ring_medial">
    <collision>
      <geometry><mesh filename="meshes/finger_medial.stl"/></geometry>
    </collision>
  </link>
  <joint name="ring_j3" type="revolute">
    <parent link="ring_medial"/>
    <child link="ring_distal"/>
    <origin xyz="0 0 0.0384" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" velocity="3" effort="0.7"/>
  </joint>
  <link name="ring_distal">
    <collision>
      <geometry><mesh filename="meshes/finger_distal.stl"/></geometry>
    </collision>
  </link>
  <joint name="ring_tip_joint" type="fixed">
    <parent link="ring_distal"/>
    <child link="ring_tip"/>
    <origin xyz="0 0 0.0557" rpy="0 0 0"/>
  </joint>
  <link name="ring_tip">
    <collision><geometry><sphere radius="0.012"/></geometry></collision>
  </link>
  <!-- thumb: base joint about its length axis, three flexion joints -->
  <joint name="thumb_j0" type="revolute">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <origin xyz="-0.0111 0 -0.0475" rpy="3.141593 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" velocity="3" effort="0.7"/>
  </joint>
  <link name="thumb_base">
    <collision>
      <geometry><mesh filename="meshes/thumb_base.stl"/></geometry>
    </collision>
  </link>
  <joint name="thumb_j1" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_proximal"/>
    <origin xyz="0 0 0.0177" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.105" upper="1.163" velocity="3" effort="0.7"/>
  </joint>
  <link name="thumb_proximal">
    <collision>
      <geometry><mesh filename="meshes/thumb_proximal.stl"/></geometry>
    </collision>
  </link>
  <joint name="thumb_j2" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_medial"/>
    <origin xyz="0 0 0.0514" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.189" upper="1.644" velocity="3" effort="0.7"/>
  </joint>
  <link name="thumb_medial">
    <collision>
      <geometry><mesh filename="meshes/thumb_medial.stl"/></geometry>
    </collision>
  </link>
  <joint name="thumb_j3" type="revolute">
    <parent link="thumb_medial"/>
    <child link="thumb_distal"/>
    <origin xyz="0 0 0.0423" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.162" upper="1.719" velocity="3" effort="0.7"/>
  </joint>
  <link name="thumb_distal">
    <collision>
      <geometry><mesh filename="meshes/thumb_distal.stl"/></geometry>
    </collision>
  </link>
  <joint name="thumb_tip_joint" type="fixed">
    <parent link="thumb_distal"/>
    <child link="thumb_tip"/>
    <origin xyz="0 0 0.0443" rpy="0 0 0"/>
  </joint>
  <link name="thumb_tip">
    <collision><geometry><sphere radius="0.012"/></geometry></collision>
  </link>
</robot>
