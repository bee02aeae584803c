cmake_minimum_required(VERSION 3.0.2)
project(tycho_recorder)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS nodes/recorder_node nodes/compressor nodes/video_writer nodes/export nodes/reprocess
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
