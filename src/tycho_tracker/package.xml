<?xml version="1.0"?>
<package format="2">
  <name>tycho_tracker</name>
  <version>0.1.0</version>
  <description>ArUco tag detection per camera; publishes tracker/positions_stamped.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>tycho_common</exec_depend>
  <exec_depend>tycho_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>cv_bridge</exec_depend>
</package>
