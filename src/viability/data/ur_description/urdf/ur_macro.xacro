<?xml version="1.0"?>
<!--
  Reconstruction for viability's tests, not the original file: a reduced ur_macro.xacro of
  Universal_Robots_ROS2_Description. It keeps what matters to a limits reader: the ROS 2 xacro
  namespace, a macro with parameters and an origin block, joint limits read from
  joint_limits.yaml with xacro.load_yaml (which understands !degrees), ${pi} expressions,
  xacro:if, inertias from physical_parameters.yaml, and a ros2_control block. Meshes and most
  arguments of the original are left out.
-->
<robot xmlns:xacro="http://wiki.ros.org/xacro">
  <xacro:macro name="cylinder_inertial" params="radius length mass *origin">
    <inertial>
      <mass value="${mass}"/>
      <xacro:insert_block name="origin"/>
      <inertia ixx="${0.0833333 * mass * (3 * radius * radius + length * length)}" ixy="0.0"
               ixz="0.0" iyy="${0.0833333 * mass * (3 * radius * radius + length * length)}"
               iyz="0.0" izz="${0.5 * mass * radius * radius}"/>
    </inertial>
  </xacro:macro>

  <xacro:macro name="ur_joint" params="tf_prefix name parent child xyz rpy">
    <joint name="${tf_prefix}${name}" type="revolute">
      <parent link="${tf_prefix}${parent}"/>
      <child link="${tf_prefix}${child}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <axis xyz="0 0 1"/>
      <limit lower="${sec_limits[name]['min_position']}" upper="${sec_limits[name]['max_position']}"
             effort="${sec_limits[name]['max_effort']}"
             velocity="${sec_limits[name]['max_velocity']}"/>
      <xacro:if value="${safety_limits}">
        <safety_controller soft_lower_limit="${sec_limits[name]['min_position'] + safety_pos_margin}"
                           soft_upper_limit="${sec_limits[name]['max_position'] - safety_pos_margin}"
                           k_position="${safety_k_position}" k_velocity="0.0"/>
      </xacro:if>
      <dynamics damping="0" friction="0"/>
    </joint>
  </xacro:macro>

  <xacro:macro name="ur_robot" params="name tf_prefix parent *origin joint_limits_parameters_file
                                       physical_parameters_file safety_limits:=false
                                       safety_pos_margin:=0.15 safety_k_position:=20">
    <xacro:property name="config_joint_limit_parameters"
                    value="${xacro.load_yaml(joint_limits_parameters_file)}"/>
    <xacro:property name="sec_limits" value="${config_joint_limit_parameters['joint_limits']}"/>
    <xacro:property name="phys" value="${xacro.load_yaml(physical_parameters_file)}"/>
    <xacro:property name="dh" value="${phys['dh_parameters']}"/>
    <xacro:property name="m" value="${phys['mass']}"/>
    <xacro:property name="cog" value="${phys['center_of_mass']}"/>
    <xacro:property name="r" value="${phys['links']['shoulder_radius']}"/>

    <link name="${tf_prefix}base_link"/>
    <link name="${tf_prefix}base_link_inertia">
      <xacro:cylinder_inertial radius="${r}" length="0.038" mass="${m['base_mass']}">
        <origin xyz="0 0 0" rpy="0 0 0"/>
      </xacro:cylinder_inertial>
    </link>
    <link name="${tf_prefix}shoulder_link">
      <xacro:cylinder_inertial radius="${r}" length="0.178" mass="${m['shoulder_mass']}">
        <origin xyz="0 0 0" rpy="0 0 0"/>
      </xacro:cylinder_inertial>
    </link>
    <link name="${tf_prefix}upper_arm_link">
      <xacro:cylinder_inertial radius="${r}" length="${-dh['a2']}" mass="${m['upper_arm_mass']}">
        <origin xyz="${-cog['upper_arm_cog'][0]} 0 ${cog['upper_arm_cog'][2]}" rpy="0 ${pi/2} 0"/>
      </xacro:cylinder_inertial>
    </link>
    <link name="${tf_prefix}forearm_link">
      <xacro:cylinder_inertial radius="${r}" length="${-dh['a3']}" mass="${m['forearm_mass']}">
        <origin xyz="${-cog['forearm_cog'][0]} 0 ${cog['forearm_cog'][2]}" rpy="0 ${pi/2} 0"/>
      </xacro:cylinder_inertial>
    </link>
    <link name="${tf_prefix}wrist_1_link">
      <xacro:cylinder_inertial radius="${r}" length="0.12" mass="${m['wrist_1_mass']}">
        <origin xyz="0 0 0" rpy="${pi/2} 0 0"/>
      </xacro:cylinder_inertial>
    </link>
    <link name="${tf_prefix}wrist_2_link">
      <xacro:cylinder_inertial radius="${r}" length="0.12" mass="${m['wrist_2_mass']}">
        <origin xyz="0 0 0" rpy="0 0 0"/>
      </xacro:cylinder_inertial>
    </link>
    <link name="${tf_prefix}wrist_3_link">
      <xacro:cylinder_inertial radius="${r}" length="0.0458" mass="${m['wrist_3_mass']}">
        <origin xyz="0 0 ${cog['wrist_3_cog'][2]}" rpy="0 0 0"/>
      </xacro:cylinder_inertial>
    </link>
    <link name="${tf_prefix}tool0"/>

    <joint name="${tf_prefix}base_joint" type="fixed">
      <parent link="${parent}"/>
      <child link="${tf_prefix}base_link"/>
      <xacro:insert_block name="origin"/>
    </joint>
    <joint name="${tf_prefix}base_link-base_link_inertia" type="fixed">
      <parent link="${tf_prefix}base_link"/>
      <child link="${tf_prefix}base_link_inertia"/>
      <origin xyz="0 0 0" rpy="0 0 ${pi}"/>
    </joint>
    <xacro:ur_joint tf_prefix="${tf_prefix}" name="shoulder_pan_joint" parent="base_link_inertia"
                    child="shoulder_link" xyz="0 0 ${dh['d1']}" rpy="0 0 0"/>
    <xacro:ur_joint tf_prefix="${tf_prefix}" name="shoulder_lift_joint" parent="shoulder_link"
                    child="upper_arm_link" xyz="0 0 0" rpy="${pi/2} 0 0"/>
    <xacro:ur_joint tf_prefix="${tf_prefix}" name="elbow_joint" parent="upper_arm_link"
                    child="forearm_link" xyz="${dh['a2']} 0 0" rpy="0 0 0"/>
    <xacro:ur_joint tf_prefix="${tf_prefix}" name="wrist_1_joint" parent="forearm_link"
                    child="wrist_1_link" xyz="${dh['a3']} 0 ${dh['d4']}" rpy="0 0 0"/>
    <xacro:ur_joint tf_prefix="${tf_prefix}" name="wrist_2_joint" parent="wrist_1_link"
                    child="wrist_2_link" xyz="0 ${-dh['d5']} 0" rpy="${pi/2} 0 0"/>
    <xacro:ur_joint tf_prefix="${tf_prefix}" name="wrist_3_joint" parent="wrist_2_link"
                    child="wrist_3_link" xyz="0 ${dh['d6']} 0" rpy="${pi/2} ${pi} ${pi}"/>
    <joint name="${tf_prefix}wrist_3-flange" type="fixed">
      <parent link="${tf_prefix}wrist_3_link"/>
      <child link="${tf_prefix}tool0"/>
      <origin xyz="0 0 0" rpy="0 ${-pi/2} ${-pi/2}"/>
    </joint>

    <ros2_control name="${name}" type="system">
      <hardware>
        <plugin>mock_components/GenericSystem</plugin>
      </hardware>
      <xacro:property name="joints" value="${['shoulder_pan_joint', 'shoulder_lift_joint',
          'elbow_joint', 'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint']}"/>
      <joint name="${tf_prefix}shoulder_pan_joint">
        <command_interface name="position"/>
        <state_interface name="position"/>
        <state_interface name="velocity"/>
      </joint>
    </ros2_control>
  </xacro:macro>
</robot>
