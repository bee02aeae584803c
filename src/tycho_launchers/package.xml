<?xml version="1.0"?>
<package format="2">
  <name>tycho_launchers</name>
  <version>0.1.0</version>
  <description>Launch files and configuration of the Tycho tracking system.</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <!-- Every package whose nodes the launch files run. robot_localization (fusion:=robot_localization, the
       default), avt_vimba_camera and image_proc (camera:=vimba) are not packaged on Debian: there use
       fusion:=builtin and the simulated cameras, or build them from source. -->
  <exec_depend>tycho_common</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>roslib</exec_depend>
  <exec_depend>rospkg</exec_depend>
  <exec_depend>tycho_cropper</exec_depend>
  <exec_depend>tycho_fusion</exec_depend>
  <exec_depend>tycho_monitor</exec_depend>
  <exec_depend>tycho_recorder</exec_depend>
  <exec_depend>tycho_sim</exec_depend>
  <exec_depend>tycho_tracker</exec_depend>
  <exec_depend>tycho_transformer</exec_depend>
  <exec_depend>robot_localization</exec_depend>
  <exec_depend>avt_vimba_camera</exec_depend>
  <exec_depend>image_proc</exec_depend>
  <exec_depend>image_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
</package>
