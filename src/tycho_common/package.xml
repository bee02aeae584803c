<?xml version="1.0"?>
<package format="2">
  <name>tycho_common</name>
  <version>0.1.0</version>
  <description>Shared helpers of the Tycho nodes: parameter declarations, atomic files, odometry messages.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>genpy</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tycho_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosnode</exec_depend>
  <exec_depend>rospkg</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
</package>
