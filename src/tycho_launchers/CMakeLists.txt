cmake_minimum_required(VERSION 3.0.2)
project(tycho_launchers)

find_package(catkin REQUIRED)
catkin_package()

install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
