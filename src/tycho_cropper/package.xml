<?xml version="1.0"?>
<package format="2">
  <name>tycho_cropper</name>
  <version>0.1.0</version>
  <description>A region of interest per camera: the polygon drawn by clicking on the live image, its mask, and image_cropped.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>tycho_common</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>cv_bridge</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tk</exec_depend>
</package>
