<?xml version="1.0"?>
<!--
  PHANToM Premium 1.5A as an exact 5-joint tree (reference/phantom-model.md §6) with the
  Cavusoglu et al. parameters (§3): l1 = 0.215, l2 = 0.170, l3 = 0.0325, l5 = -0.0368, l6 = 0.0527 m.

  base_link axes: X toward the user, Y user's right, Z up; origin = end effector at theta = 0.
  Tree coordinates q_tree = G theta with the constant coupling declared in <phantom_ctrl_coupling>
  below (theta = Cavusoglu angles: theta1 yaw, theta2 upper-arm elevation, theta3 absolute forearm).

  Armature variant (§6 pitfall 2): be's and df's inertia about the shoulder axis (iyy) is reduced
  by 4.5e-5 and 2.4e-5 kg m^2 so that every body is physically consistent; the removed amounts
  are declared as joint armature of `shoulder` and `drive3` (unit rows of G, so they land only on
  M22 and M33).

  Inertias are about each link's COM, in link axes (all parallel to base_link at theta = 0).
-->
<robot name="phantom_premium">

  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.25 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="-0.215 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.16 0.16 0.04"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <link name="device">
    <visual>
      <geometry><sphere radius="0.0015"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="device_fixed" type="fixed">
    <parent link="base_link"/>
    <child link="device"/>
    <!-- columns of R in base coordinates: x = base Y, y = base Z, z = base X -->
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>

  <link name="turret">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1e-6"/>
      <inertia ixx="5.935e-4" ixy="0" ixz="0" iyy="5.935e-4" iyz="0" izz="1.187e-3"/>
    </inertial>
    <visual>
      <!-- from the base box's top face (z = -0.04 in base_link) up to the shoulder axis -->
      <origin xyz="0 0 -0.105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.21"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="yaw" type="revolute">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="-0.215 0 0.170" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="0.38" velocity="10"/>
  </joint>

  <link name="upper_arm_be">
    <inertial>
      <origin xyz="-0.0368 0 0" rpy="0 0 0"/>
      <mass value="0.2359"/>
      <inertia ixx="0.591e-4" ixy="0" ixz="0" iyy="7.44534784e-4" iyz="0" izz="6.86534784e-4"/>
    </inertial>
    <visual>
      <origin xyz="0.0891 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.2518"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm_be"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.07" upper="1.97" effort="0.32" velocity="10"/>
  </joint>

  <link name="a_forearm">
    <inertial>
      <origin xyz="0 0 -0.085" rpy="0 0 0"/>
      <mass value="0.0202"/>
      <inertia ixx="0.4864e-4" ixy="0" ixz="0" iyy="0.4864e-4" iyz="0" izz="0.001843e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.170"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm_be"/>
    <child link="a_forearm"/>
    <origin xyz="0.215 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- relative angle theta3 - theta2 -->
    <limit lower="-0.93" upper="0.95" effort="0" velocity="10"/>
  </joint>

  <link name="ee">
    <visual>
      <geometry><sphere radius="0.006"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <joint name="ee_fixed" type="fixed">
    <parent link="a_forearm"/>
    <child link="ee"/>
    <origin xyz="0 0 -0.170" rpy="0 0 0"/>
  </joint>

  <link name="drive_df">
    <inertial>
      <origin xyz="0 0 0.0527" rpy="0 0 0"/>
      <mass value="0.1906"/>
      <inertia ixx="9.5248526e-5" ixy="0" ixz="0" iyy="1.57648526e-4" iyz="0" izz="0.629e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.01 0.012 0.085"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="drive3" type="revolute">
    <parent link="turret"/>
    <child link="drive_df"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.4" upper="2.92" effort="0.32" velocity="10"/>
  </joint>

  <link name="link_c">
    <inertial>
      <origin xyz="0.1075 0 0" rpy="0 0 0"/>
      <mass value="0.0249"/>
      <inertia ixx="0.0051e-4" ixy="0" ixz="0" iyy="0.959e-4" iyz="0" izz="0.959e-4"/>
    </inertial>
    <visual>
      <origin xyz="0.1075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.003" length="0.215"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="parallel" type="revolute">
    <parent link="drive_df"/>
    <child link="link_c"/>
    <origin xyz="0 0 -0.0325" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- relative angle theta2 - theta3 (mirror of the elbow range) -->
    <limit lower="-0.95" upper="0.93" effort="0" velocity="10"/>
  </joint>

  <!--
    phantom_ctrl coupling: q_tree = G theta. <actuated> order defines the columns of G; each
    <joint> gives one row (its coefficients on the actuated coordinates). <armature> adds a
    rotor-like inertia [kg m^2] to a tree joint (pinocchio model.armature).
  -->
  <phantom_ctrl_coupling>
    <actuated name="theta1"/>
    <actuated name="theta2"/>
    <actuated name="theta3"/>
    <joint name="yaw" coefficients="1 0 0"/>
    <joint name="shoulder" coefficients="0 1 0"/>
    <joint name="elbow" coefficients="0 -1 1"/>
    <joint name="drive3" coefficients="0 0 1"/>
    <joint name="parallel" coefficients="0 1 -1"/>
    <armature joint="shoulder" value="4.5e-5"/>
    <armature joint="drive3" value="2.4e-5"/>
  </phantom_ctrl_coupling>

</robot>
