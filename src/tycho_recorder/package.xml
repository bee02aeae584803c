<?xml version="1.0"?>
<package format="2">
  <name>tycho_recorder</name>
  <version>0.1.0</version>
  <description>Records each experiment into two bags on ARGoS's signal (or a service call), confirms that they are recording and closed; compresses camera images where no image_transport plugin does.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>tycho_common</exec_depend>
  <exec_depend>tycho_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>roslib</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>cv_bridge</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>tycho_transformer</exec_depend>
  <exec_depend>tycho_fusion</exec_depend>
  <exec_depend>tycho_tracker</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>genpy</exec_depend>
  <exec_depend>rospkg</exec_depend>
</package>
