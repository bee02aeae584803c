<?xml version="1.0"?>
<package format="2">
  <name>tycho_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the Tycho tracking system: every tag pose of one camera frame (TagPoses).</description>
  <maintainer email="tycho@example.org">Tycho maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
