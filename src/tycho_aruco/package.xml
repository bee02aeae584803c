<?xml version="1.0"?>
<package format="2">
  <name>tycho_aruco</name>
  <version>0.1.0</version>
  <description>ArUco analysis: the detection rate of each tag per camera from recorded bags, its figures and ranking.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>tycho_common</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
</package>
