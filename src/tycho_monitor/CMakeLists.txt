cmake_minimum_required(VERSION 3.0.2)
project(tycho_monitor)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS nodes/consistency nodes/markers nodes/status
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
