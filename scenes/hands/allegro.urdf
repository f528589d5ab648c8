<?xml version="1.0"?>
<!--
  An Allegro-like right hand (Wonik Robotics Allegro Hand v4: four fingers of four revolute
  joints, an opposed thumb), written for dexcore from the published kinematic numbers.

  Sources of the numbers:
  - Joint origins, axes and limits, the palm's collision box and the fingertip radius: the
    Allegro Hand's public ROS description (SimLab/Wonik `allegro_hand_description`,
    allegro_hand_description_right.urdf: joint_0.0 ... joint_15.0, link_3.0_tip), the same
    numbers as MuJoCo Menagerie's `wonik_allegro/right_hand.xml` (BSD-2-Clause, SimLab).
    Finger bases at y = +-0.0435 m and 0 (index and ring tilted by 5 degrees about x), joint
    offsets 0.0164 / 0.054 / 0.0384 m and 0.0267 m to the fingertip centre; thumb base at
    (-0.0182, 0.019333, -0.045987) m, turned by rpy (0, -95, -90) degrees, offsets
    (-0.027, 0.005, 0.0399) / 0.0177 / 0.0514 m and 0.0423 m to the fingertip centre.
  - Link widths: the published collision boxes are 19.6 mm x 27.5 mm in section; each
    phalanx here is a capsule of radius 9.8 mm (half the 19.6 mm width), and each distal
    phalanx a capsule of the fingertip's radius, 12 mm, ending in the fingertip ball,
    because dexcore's fingertip link must be no wider than its fingertip. The thumb's base
    link is a capsule of radius 10 mm along its offset to the next joint.

  Frames: the palm link's frame is the world frame; fingers stand along +z at q = 0 and
  flex toward +x, the side the thumb opposes them from. `capsule` is urdf-rs's extension of
  URDF (as in MJCF: radius and the length of the segment between the two cap centres).
  allegro.xml is the same hand in MJCF; scenes/hands/allegro.toml is the adapter.
-->
<robot name="allegro">
  <link name="palm">
    <collision>
      <origin xyz="-0.0093 0 -0.0475"/>
      <geometry><box size="0.0408 0.113 0.095"/></geometry>
    </collision>
  </link>
  <!-- index finger -->
  <link name="ff_base">
    <collision>
      <origin xyz="0 0 0.0082"/>
      <geometry><capsule radius="0.0098" length="0.0164"/></geometry>
    </collision>
  </link>
  <joint name="ffj0" type="revolute">
    <parent link="palm"/>
    <child link="ff_base"/>
    <origin xyz="0 0.0435 -0.001542" rpy="-0.08726646259971647 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="ff_proximal">
    <collision>
      <origin xyz="0 0 0.027"/>
      <geometry><capsule radius="0.0098" length="0.046"/></geometry>
    </collision>
  </link>
  <joint name="ffj1" type="revolute">
    <parent link="ff_base"/>
    <child link="ff_proximal"/>
    <origin xyz="0 0 0.0164"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="ff_medial">
    <collision>
      <origin xyz="0 0 0.0192"/>
      <geometry><capsule radius="0.0098" length="0.0304"/></geometry>
    </collision>
  </link>
  <joint name="ffj2" type="revolute">
    <parent link="ff_proximal"/>
    <child link="ff_medial"/>
    <origin xyz="0 0 0.054"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="ff_distal">
    <collision>
      <origin xyz="0 0 0.01635"/>
      <geometry><capsule radius="0.012" length="0.0207"/></geometry>
    </collision>
  </link>
  <joint name="ffj3" type="revolute">
    <parent link="ff_medial"/>
    <child link="ff_distal"/>
    <origin xyz="0 0 0.0384"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="ff_tip">
    <collision>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="ff_tip_joint" type="fixed">
    <parent link="ff_distal"/>
    <child link="ff_tip"/>
    <origin xyz="0 0 0.0267"/>
  </joint>
  <!-- middle finger -->
  <link name="mf_base">
    <collision>
      <origin xyz="0 0 0.0082"/>
      <geometry><capsule radius="0.0098" length="0.0164"/></geometry>
    </collision>
  </link>
  <joint name="mfj0" type="revolute">
    <parent link="palm"/>
    <child link="mf_base"/>
    <origin xyz="0 0 0.0007" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="mf_proximal">
    <collision>
      <origin xyz="0 0 0.027"/>
      <geometry><capsule radius="0.0098" length="0.046"/></geometry>
    </collision>
  </link>
  <joint name="mfj1" type="revolute">
    <parent link="mf_base"/>
    <child link="mf_proximal"/>
    <origin xyz="0 0 0.0164"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="mf_medial">
    <collision>
      <origin xyz="0 0 0.0192"/>
      <geometry><capsule radius="0.0098" length="0.0304"/></geometry>
    </collision>
  </link>
  <joint name="mfj2" type="revolute">
    <parent link="mf_proximal"/>
    <child link="mf_medial"/>
    <origin xyz="0 0 0.054"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="mf_distal">
    <collision>
      <origin xyz="0 0 0.01635"/>
      <geometry><capsule radius="0.012" length="0.0207"/></geometry>
    </collision>
  </link>
  <joint name="mfj3" type="revolute">
    <parent link="mf_medial"/>
    <child link="mf_distal"/>
    <origin xyz="0 0 0.0384"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="mf_tip">
    <collision>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="mf_tip_joint" type="fixed">
    <parent link="mf_distal"/>
    <child link="mf_tip"/>
    <origin xyz="0 0 0.0267"/>
  </joint>
  <!-- ring finger -->
  <link name="rf_base">
    <collision>
      <origin xyz="0 0 0.0082"/>
      <geometry><capsule radius="0.0098" length="0.0164"/></geometry>
    </collision>
  </link>
  <joint name="rfj0" type="revolute">
    <parent link="palm"/>
    <child link="rf_base"/>
    <origin xyz="0 -0.0435 -0.001542" rpy="0.08726646259971647 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.47" upper="0.47" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="rf_proximal">
    <collision>
      <origin xyz="0 0 0.027"/>
      <geometry><capsule radius="0.0098" length="0.046"/></geometry>
    </collision>
  </link>
  <joint name="rfj1" type="revolute">
    <parent link="rf_base"/>
    <child link="rf_proximal"/>
    <origin xyz="0 0 0.0164"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.196" upper="1.61" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="rf_medial">
    <collision>
      <origin xyz="0 0 0.0192"/>
      <geometry><capsule radius="0.0098" length="0.0304"/></geometry>
    </collision>
  </link>
  <joint name="rfj2" type="revolute">
    <parent link="rf_proximal"/>
    <child link="rf_medial"/>
    <origin xyz="0 0 0.054"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.174" upper="1.709" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="rf_distal">
    <collision>
      <origin xyz="0 0 0.01635"/>
      <geometry><capsule radius="0.012" length="0.0207"/></geometry>
    </collision>
  </link>
  <joint name="rfj3" type="revolute">
    <parent link="rf_medial"/>
    <child link="rf_distal"/>
    <origin xyz="0 0 0.0384"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.227" upper="1.618" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="rf_tip">
    <collision>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="rf_tip_joint" type="fixed">
    <parent link="rf_distal"/>
    <child link="rf_tip"/>
    <origin xyz="0 0 0.0267"/>
  </joint>
  <!-- thumb -->
  <link name="th_base">
    <collision>
      <origin xyz="-0.0108 0.002 0.01596" rpy="-0.10341402502864462 -0.5949109565113154 0"/>
      <geometry><capsule radius="0.01" length="0.03874850190652537"/></geometry>
    </collision>
  </link>
  <joint name="thj0" type="revolute">
    <parent link="palm"/>
    <child link="th_base"/>
    <origin xyz="-0.0182 0.019333 -0.045987" rpy="0 -1.6580627893946132 -1.5707963267948966"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.263" upper="1.396" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="th_proximal">
    <collision>
      <origin xyz="0 0 0.00885"/>
      <geometry><capsule radius="0.0098" length="0.0177"/></geometry>
    </collision>
  </link>
  <joint name="thj1" type="revolute">
    <parent link="th_base"/>
    <child link="th_proximal"/>
    <origin xyz="-0.027 0.005 0.0399"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.105" upper="1.163" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="th_medial">
    <collision>
      <origin xyz="0 0 0.0257"/>
      <geometry><capsule radius="0.0098" length="0.0434"/></geometry>
    </collision>
  </link>
  <joint name="thj2" type="revolute">
    <parent link="th_proximal"/>
    <child link="th_medial"/>
    <origin xyz="0 0 0.0177"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.189" upper="1.644" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="th_distal">
    <collision>
      <origin xyz="0 0 0.02415"/>
      <geometry><capsule radius="0.012" length="0.0363"/></geometry>
    </collision>
  </link>
  <joint name="thj3" type="revolute">
    <parent link="th_medial"/>
    <child link="th_distal"/>
    <origin xyz="0 0 0.0514"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.162" upper="1.719" effort="0.7" velocity="6.28"/>
  </joint>
  <link name="th_tip">
    <collision>
      <geometry><sphere radius="0.012"/></geometry>
    </collision>
  </link>
  <joint name="th_tip_joint" type="fixed">
    <parent link="th_distal"/>
    <child link="th_tip"/>
    <origin xyz="0 0 0.0423"/>
  </joint>
</robot>
