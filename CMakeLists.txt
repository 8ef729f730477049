cmake_minimum_required(VERSION 3.18)
# The version is written once, in python/rac/_version.py.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/python/rac/_version.py" _rac_version_line REGEX "^__version__")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" RAC_VERSION "${_rac_version_line}")
project(rac VERSION ${RAC_VERSION} DESCRIPTION "Robust adaptive task-space control of manipulators" LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/FindEigenFallback.cmake)

if(DEFINED SKBUILD)
  set(_rac_default_python ON)
else()
  set(_rac_default_python OFF)
endif()
option(RAC_BUILD_PYTHON "Build the Python extension rac._core" ${_rac_default_python})
option(RAC_BUILD_TESTS "Build the C++ tests (CTest)" OFF)
option(RAC_BUILD_BENCH "Build the C++ benchmarks" OFF)
option(RAC_BUILD_EXAMPLES "Build the real-time example" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(RAC_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
else()
  find_package(Python 3.9 COMPONENTS Interpreter QUIET)
endif()
rac_find_eigen()

# The header-only library.
add_library(rac INTERFACE)
add_library(rac::rac ALIAS rac)
target_include_directories(rac INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>)
target_link_libraries(rac INTERFACE Eigen3::Eigen)
target_compile_features(rac INTERFACE cxx_std_17)

# Install: headers + CMake package config, so that `find_package(rac CONFIG)` works.
# Inside the wheel everything lands under the package folder `rac/`.
if(DEFINED SKBUILD)
  set(RAC_INSTALL_INCLUDEDIR rac/include)
  set(RAC_INSTALL_CMAKEDIR rac/share/cmake/rac)
else()
  set(RAC_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR})
  set(RAC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/rac)
endif()
set_target_properties(rac PROPERTIES EXPORT_NAME rac)
target_include_directories(rac INTERFACE $<INSTALL_INTERFACE:${RAC_INSTALL_INCLUDEDIR}>)
install(DIRECTORY cpp/include/rac DESTINATION ${RAC_INSTALL_INCLUDEDIR})
install(TARGETS rac EXPORT racTargets)
install(EXPORT racTargets NAMESPACE rac:: DESTINATION ${RAC_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/racConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/racConfig.cmake
  INSTALL_DESTINATION ${RAC_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/racConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/racConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/racConfigVersion.cmake
  cmake/FindEigenFallback.cmake DESTINATION ${RAC_INSTALL_CMAKEDIR})

# Optional component `urdf`: the C++ URDF loader rac/chain/urdf_loader.hpp over urdfdom
# (find_package(rac COMPONENTS urdf) -> rac::urdf; Debian liburdfdom-dev or PyPI
# cmeel-urdfdom + cmeel-urdfdom-headers). The header is installed always, the target
# exists where urdfdom is found: the core stays header-only Eigen.
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/FindUrdfdomFallback.cmake)
install(DIRECTORY cpp/urdf/include/rac DESTINATION ${RAC_INSTALL_INCLUDEDIR})
install(FILES cmake/FindUrdfdomFallback.cmake DESTINATION ${RAC_INSTALL_CMAKEDIR})
option(RAC_WITH_URDF "Configure rac::urdf (the C++ URDF loader) when urdfdom is found" ON)
if(RAC_WITH_URDF)
  rac_find_urdfdom()
  if(urdfdom_FOUND)
    add_library(rac_urdf INTERFACE)
    add_library(rac::urdf ALIAS rac_urdf)
    target_include_directories(rac_urdf INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/urdf/include>)
    target_link_libraries(rac_urdf INTERFACE rac::rac urdfdom::urdfdom_model console_bridge::console_bridge)
    message(STATUS "rac: urdfdom found: rac::urdf (C++ URDF loader) configured")
  endif()
endif()

if(RAC_BUILD_PYTHON)
  find_package(pybind11 CONFIG REQUIRED)
  if(DEFINED SKBUILD)
    # pip's isolated build environment has a new path each time: mirror its headers so
    # that a second `pip install .` reuses the build (cmake/MirrorIncludes.cmake).
    include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/MirrorIncludes.cmake)
    rac_mirror_includes(pybind11::pybind11_headers pybind11 "${pybind11_VERSION}")
    rac_mirror_includes(Eigen3::Eigen eigen3 "${Eigen3_VERSION}")
  endif()
  # No link-time optimisation (pybind11's default in Release): across the four binding
  # units GCC's LTO inlines less of the chain loops; the 10 s Panda loop from Python took
  # 111 ms with it and 96 ms without (two-link simulate 2.15 vs 2.21 ms), bench/README.md.
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
  # The module's target lives in python/src/CMakeLists.txt so that its objects sit in
  # build/python/src/CMakeFiles, which survives a new isolated environment (see there).
  add_subdirectory(python/src)
endif()

if(RAC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(RAC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(RAC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
