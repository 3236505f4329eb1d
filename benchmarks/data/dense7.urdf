<?xml version="1.0"?>
<!-- A dense 7-joint revolute arm for benchmarks/bench_compiled.py: every joint origin
     offset and rotated (rpy), axes not along z, full inertia tensors in rotated inertial frames.
     Made once with numpy.random.default_rng(7); the numbers carry no meaning beyond being generic. -->
<robot name="dense7">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="-0.0320 0.0598 -0.0792" rpy="0.6425 0.5941 -0.0641"/>
      <mass value="2.8753"/>
      <inertia ixx="0.012247" ixy="0" ixz="0" iyy="0.014778" iyz="0" izz="0.022697"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.0007 0.0086 0.0793" rpy="0.5853 0.2444 0.9779"/>
      <mass value="1.9091"/>
      <inertia ixx="0.004697" ixy="0" ixz="0" iyy="0.004851" iyz="0" izz="0.003399"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="-0.0743 0.0024 -0.0054" rpy="0.8343 0.2585 0.0282"/>
      <mass value="1.6459"/>
      <inertia ixx="0.004556" ixy="0" ixz="0" iyy="0.001397" iyz="0" izz="0.005005"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.0307 -0.0479 -0.0209" rpy="-0.9925 0.6601 -0.6911"/>
      <mass value="2.4906"/>
      <inertia ixx="0.002194" ixy="0" ixz="0" iyy="0.003680" iyz="0" izz="0.002624"/>
    </inertial>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="0.0224 0.0387 -0.0654" rpy="0.0823 0.0155 0.7427"/>
      <mass value="1.8028"/>
      <inertia ixx="0.010703" ixy="0" ixz="0" iyy="0.014911" iyz="0" izz="0.011147"/>
    </inertial>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="-0.0283 -0.0560 0.0506" rpy="-0.2411 0.9575 0.1800"/>
      <mass value="2.0838"/>
      <inertia ixx="0.003488" ixy="0" ixz="0" iyy="0.007821" iyz="0" izz="0.005661"/>
    </inertial>
  </link>
  <link name="link7">
    <inertial>
      <origin xyz="-0.0095 -0.0417 -0.0156" rpy="-0.8066 0.9357 -0.5700"/>
      <mass value="2.8152"/>
      <inertia ixx="0.009562" ixy="0" ixz="0" iyy="0.008907" iyz="0" izz="0.015454"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.0487 -0.1105 0.1035" rpy="1.3348 1.2118 0.2092"/>
    <axis xyz="-0.3547 0.2887 -0.8893"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0157 -0.0958 0.1152" rpy="0.4247 0.2091 -0.3711"/>
    <axis xyz="-0.1562 0.9509 -0.2672"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.1129 -0.0097 0.0143" rpy="-0.5335 0.7540 -1.4244"/>
    <axis xyz="-0.3150 0.8281 0.4638"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.1401 0.0473 -0.0215" rpy="0.0712 1.1184 -0.4674"/>
    <axis xyz="-0.5995 0.1610 -0.7840"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.0057 0.0796 0.1228" rpy="-1.0468 1.3003 -1.4845"/>
    <axis xyz="-0.7597 0.2501 0.6003"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="-0.0243 0.0946 -0.1457" rpy="0.3854 0.8791 0.0390"/>
    <axis xyz="0.0325 -0.9704 0.2391"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="-0.0411 -0.0962 -0.0462" rpy="1.3444 0.2200 -0.4798"/>
    <axis xyz="-0.8595 -0.4868 0.1561"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
</robot>
