# examples/: works inside the main build (rac::rac already defined) and standalone
# against an installed rac:
#   cmake -S examples -B build-ex -DCMAKE_PREFIX_PATH=<rac install prefix>
cmake_minimum_required(VERSION 3.18)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(rac_examples LANGUAGES CXX)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

if(NOT TARGET rac::rac)
  # urdf: the optional component rac::urdf (the C++ URDF loader over urdfdom) for urdf_loop
  find_package(rac CONFIG REQUIRED OPTIONAL_COMPONENTS urdf)
endif()

add_executable(rt_loop rt_loop.cpp)
target_link_libraries(rt_loop PRIVATE rac::rac)
target_compile_features(rt_loop PRIVATE cxx_std_17)

add_executable(panda_loop panda_loop.cpp)
target_link_libraries(panda_loop PRIVATE rac::rac)
target_compile_features(panda_loop PRIVATE cxx_std_17)

# urdf_loop: an arm read from a URDF at run time; needs the optional component rac::urdf
# (urdfdom: Debian liburdfdom-dev, or PyPI cmeel-urdfdom + cmeel-urdfdom-headers).
if(TARGET rac::urdf)
  add_executable(urdf_loop urdf_loop.cpp)
  target_link_libraries(urdf_loop PRIVATE rac::urdf)
  target_compile_features(urdf_loop PRIVATE cxx_std_17)
else()
  message(STATUS "rac examples: urdfdom not found, urdf_loop not built (pip install cmeel-urdfdom cmeel-urdfdom-headers)")
endif()
