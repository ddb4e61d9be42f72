<?xml version="1.0"?>
<!-- Reconstruction for viability's tests, not the original file: the package manifest of
     Universal_Robots_ROS2_Description, reduced to what xacro's $(find ur_description) needs. -->
<package format="3">
  <name>ur_description</name>
  <version>2.1.0</version>
  <description>URDF description for Universal Robots (reduced reconstruction)</description>
  <maintainer email="none@example.com">viability developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
