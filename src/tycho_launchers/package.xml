<?xml version="1.0"?>
<package format="2">
  <name>tycho_launchers</name>
  <version>0.1.0</version>
  <description>Launch files and configuration of the Tycho tracking system.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>tycho_sim</exec_depend>
  <exec_depend>tycho_monitor</exec_depend>
  <exec_depend>tycho_cropper</exec_depend>
  <exec_depend>tycho_recorder</exec_depend>
  <exec_depend>rviz</exec_depend>
</package>
