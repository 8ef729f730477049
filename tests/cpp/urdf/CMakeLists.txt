# The C++ URDF loader's check program (built by tests/python/test_urdf_cpp.py): a small
# project that takes rac from the source tree and links the optional component rac::urdf.
cmake_minimum_required(VERSION 3.18)
project(rac_urdf_check LANGUAGES CXX)
get_filename_component(RAC_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../../.." ABSOLUTE)
add_subdirectory(${RAC_ROOT} rac)
if(NOT TARGET rac::urdf)
  message(FATAL_ERROR "rac::urdf was not configured: urdfdom not found (pip install cmeel-urdfdom cmeel-urdfdom-headers)")
endif()
add_executable(urdf_to_json urdf_to_json.cpp)
target_link_libraries(urdf_to_json PRIVATE rac::urdf)
