cmake_minimum_required(VERSION 3.0.2)
project(tycho_common)

find_package(catkin REQUIRED)
catkin_python_setup()
# One BLAS thread per process in every shell that sources the workspace (env-hooks/).
catkin_add_env_hooks(10.tycho_blas_threads SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)
catkin_package()
