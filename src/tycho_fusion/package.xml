<?xml version="1.0"?>
<package format="2">
  <name>tycho_fusion</name>
  <version>0.1.0</version>
  <description>Built-in fusion of the cameras' tag poses, for machines without robot_localization: one node for every tag, robot_localization's topics, frames and UKF configuration.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>tycho_common</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>tycho_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
</package>
