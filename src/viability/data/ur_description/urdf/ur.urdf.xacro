<?xml version="1.0"?>
<!--
  Reconstruction for viability's tests, not the original file: ur.urdf.xacro of
  Universal_Robots_ROS2_Description (ROS 2 namespace http://wiki.ros.org/xacro), which includes
  the main macro through $(find ur_description) and takes ur_type:=ur3|ur5|ur10|... as an arg.
  Only config/ur10 is reconstructed here. Expand as its launch files do:
  xacro ur.urdf.xacro name:=ur ur_type:=ur10
-->
<robot xmlns:xacro="http://wiki.ros.org/xacro" name="$(arg name)">
  <!-- robot name parameter -->
  <xacro:arg name="name" default="ur"/>
  <!-- import main macro -->
  <xacro:include filename="$(find ur_description)/urdf/ur_macro.xacro"/>

  <!-- possible 'ur_type' values: ur3, ur3e, ur5, ur5e, ur10, ur10e, ur16e, ur20, ur30 -->
  <!-- the default value should raise an error in case this was called without defining the type -->
  <xacro:arg name="ur_type" default="ur5x"/>

  <!-- parameters -->
  <xacro:arg name="tf_prefix" default=""/>
  <xacro:arg name="joint_limit_params"
             default="$(find ur_description)/config/$(arg ur_type)/joint_limits.yaml"/>
  <xacro:arg name="physical_params"
             default="$(find ur_description)/config/$(arg ur_type)/physical_parameters.yaml"/>
  <xacro:arg name="safety_limits" default="false"/>

  <link name="world"/>
  <!-- arm -->
  <xacro:ur_robot name="$(arg name)" tf_prefix="$(arg tf_prefix)" parent="world"
                  joint_limits_parameters_file="$(arg joint_limit_params)"
                  physical_parameters_file="$(arg physical_params)"
                  safety_limits="$(arg safety_limits)">
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </xacro:ur_robot>
</robot>
