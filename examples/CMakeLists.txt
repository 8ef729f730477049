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
  find_package(rac CONFIG REQUIRED)
endif()

add_executable(rt_loop rt_loop.cpp)
target_link_libraries(rt_loop PRIVATE rac::rac)
target_compile_features(rt_loop PRIVATE cxx_std_17)

add_executable(panda_loop panda_loop.cpp)
target_link_libraries(panda_loop PRIVATE rac::rac)
target_compile_features(panda_loop PRIVATE cxx_std_17)
