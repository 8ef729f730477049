# C++ benchmarks (built with -DRAC_BUILD_BENCH=ON). Nothing here is a test: the
# figures are written to JSON (bench/results/) and read by people, never asserted.
#
#   rac_bench_latency         default flags of the build type (what users get)
#   rac_bench_latency_native  the same with -march=native (RAC_BENCH_NATIVE, default ON)
#   rac_bench_pinocchio       Pinocchio's M, C, G, regressor in C++ (only if pinocchio is found)
#   rac_bench_task            the task controller step (Panda, UR5; Panda also from Pinocchio calls)
#   rac_bench_task_two_link   the two-link step alone (and _ref against RAC_BENCH_REF_INCLUDE)
#   target rac_bench_run      runs them and writes bench/results/cpp_*.json
#
# Provenance: every results JSON records the commit the binary was built from and
# whether the tree was dirty (rac_bench_provenance, regenerated at every build from
# `git rev-parse HEAD` / `git status`, bench/provenance.cmake), the rac version
# (RAC_BENCH_RAC_VERSION), the compiler (RAC_BENCH_COMPILER: CMAKE_CXX_COMPILER_ID and
# _VERSION) and the flags (RAC_BENCH_FLAGS: those of the build type plus the target's).
include(CheckCXXCompilerFlag)

option(RAC_BENCH_NATIVE "Also build the benchmarks with -march=native" ON)
option(RAC_BENCH_PINOCCHIO "Build the Pinocchio C++ peer benchmark if pinocchio is found" ON)

string(TOUPPER "${CMAKE_BUILD_TYPE}" _rac_bt)
set(_rac_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_rac_bt}} -std=c++17")
string(STRIP "${_rac_bench_flags}" _rac_bench_flags)
set(_rac_results ${CMAKE_CURRENT_SOURCE_DIR}/results)

set(_rac_prov_cpp ${CMAKE_CURRENT_BINARY_DIR}/bench_provenance.cpp)
set(_rac_prov_cmd ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${_rac_prov_cpp}
                  -P ${CMAKE_CURRENT_SOURCE_DIR}/provenance.cmake)
execute_process(COMMAND ${_rac_prov_cmd})  # so that the file exists at configure time
add_custom_target(rac_bench_provenance_gen COMMAND ${_rac_prov_cmd} BYPRODUCTS ${_rac_prov_cpp}
                  COMMENT "rac bench: git commit of the tree" VERBATIM)
add_library(rac_bench_provenance STATIC ${_rac_prov_cpp})
add_dependencies(rac_bench_provenance rac_bench_provenance_gen)
set(_rac_bench_compiler "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")

function(rac_bench_target name source variant extra_flags)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE rac::rac rac_bench_provenance)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)  # alloc_count.hpp
  target_compile_features(${name} PRIVATE cxx_std_17)
  set(_f "${_rac_bench_flags}")
  if(extra_flags)
    target_compile_options(${name} PRIVATE ${extra_flags})
    string(REPLACE ";" " " _e "${extra_flags}")
    set(_f "${_f} ${_e}")
  endif()
  target_compile_definitions(${name} PRIVATE RAC_BENCH_FLAGS="${_f}" RAC_BENCH_VARIANT="${variant}"
                             RAC_BENCH_COMPILER="${_rac_bench_compiler}" RAC_BENCH_RAC_VERSION="${PROJECT_VERSION}"
                             RAC_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    # tests/cpp/alloc_count.hpp defines malloc and friends: they must not be treated as builtins.
    target_compile_options(${name} PRIVATE -fno-builtin-malloc -fno-builtin-calloc -fno-builtin-realloc
                                           -fno-builtin-free)
  endif()
endfunction()

rac_bench_target(rac_bench_latency bench_latency.cpp "default" "")
set(_rac_run COMMAND rac_bench_latency --out ${_rac_results}/cpp_latency.json)

check_cxx_compiler_flag(-march=native RAC_HAVE_MARCH_NATIVE)
if(RAC_BENCH_NATIVE AND RAC_HAVE_MARCH_NATIVE)
  rac_bench_target(rac_bench_latency_native bench_latency.cpp "march-native" "-march=native")
  list(APPEND _rac_run COMMAND rac_bench_latency_native --out ${_rac_results}/cpp_latency_native.json)
endif()

# Optional peer: Pinocchio from C++. The `pin` wheel ships its headers, CMake config
# and boost under cmeel.prefix; ask cmeel for the prefix when it is importable.
if(RAC_BENCH_PINOCCHIO)
  if(Python_EXECUTABLE)
    execute_process(COMMAND ${Python_EXECUTABLE} -m cmeel cmake OUTPUT_VARIABLE _rac_cmeel
                    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rac_cmeel_rc)
    if(_rac_cmeel_rc EQUAL 0 AND _rac_cmeel)
      list(APPEND CMAKE_PREFIX_PATH ${_rac_cmeel})
    endif()
  endif()
  # Header-only use (the algorithms are templates, compiled into this target): the
  # wheel's pinocchioConfig.cmake needs urdfdom_headers, which the wheel lacks.
  find_path(RAC_PINOCCHIO_INCLUDE pinocchio/multibody.hpp HINTS ${_rac_cmeel}/include)
  find_path(RAC_BOOST_INCLUDE boost/mpl/vector.hpp HINTS ${_rac_cmeel}/include)
  if(RAC_PINOCCHIO_INCLUDE AND RAC_BOOST_INCLUDE)
    message(STATUS "rac bench: Pinocchio headers in ${RAC_PINOCCHIO_INCLUDE}, building rac_bench_pinocchio")
    rac_bench_target(rac_bench_pinocchio bench_pinocchio.cpp "default" "")
    target_include_directories(rac_bench_pinocchio SYSTEM PRIVATE ${RAC_PINOCCHIO_INCLUDE} ${RAC_BOOST_INCLUDE})
    # pinocchio::pinocchio_headers' interface definitions.
    target_compile_definitions(rac_bench_pinocchio PRIVATE BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                               BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12)
    list(APPEND _rac_run COMMAND rac_bench_pinocchio --out ${_rac_results}/cpp_pinocchio.json)
  else()
    message(STATUS "rac bench: Pinocchio headers not found, rac_bench_pinocchio skipped (pip install pin)")
  endif()
endif()

# rac_bench_chain: the serial-chain core (rac/chain/) against Pinocchio on the Panda and
# the UR5 (example-robot-data's URDFs, loaded by Pinocchio's URDF parser: links the pin
# wheel's libpinocchio_parsers). Needs `pip install pin example-robot-data`.
if(RAC_BENCH_PINOCCHIO AND RAC_PINOCCHIO_INCLUDE AND RAC_BOOST_INCLUDE)
  set(_rac_erd ${_rac_cmeel}/share/example-robot-data/robots)
  find_file(RAC_PANDA_URDF panda.urdf HINTS ${_rac_erd}/panda_description/urdf NO_DEFAULT_PATH)
  find_file(RAC_UR5_URDF ur5_robot.urdf HINTS ${_rac_erd}/ur_description/urdf NO_DEFAULT_PATH)
  find_path(RAC_URDFDOM_HEADERS urdf_model/model.h HINTS ${_rac_cmeel}/include/urdfdom_headers)
  find_library(RAC_PINOCCHIO_PARSERS pinocchio_parsers HINTS ${_rac_cmeel}/lib)
  find_library(RAC_PINOCCHIO_DEFAULT pinocchio_default HINTS ${_rac_cmeel}/lib)
  find_library(RAC_URDFDOM_MODEL urdfdom_model HINTS ${_rac_cmeel}/lib)
  if(RAC_PANDA_URDF AND RAC_UR5_URDF AND RAC_URDFDOM_HEADERS AND RAC_PINOCCHIO_PARSERS AND RAC_PINOCCHIO_DEFAULT
     AND RAC_URDFDOM_MODEL)
    message(STATUS "rac bench: building rac_bench_chain (Panda, UR5 from ${_rac_erd})")
    rac_bench_target(rac_bench_chain bench_chain.cpp "default" "")
    target_include_directories(rac_bench_chain SYSTEM PRIVATE ${RAC_PINOCCHIO_INCLUDE} ${RAC_BOOST_INCLUDE}
                               ${RAC_URDFDOM_HEADERS})
    target_compile_definitions(rac_bench_chain PRIVATE BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                               BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12
                               RAC_PANDA_URDF="${RAC_PANDA_URDF}" RAC_UR5_URDF="${RAC_UR5_URDF}")
    target_link_libraries(rac_bench_chain PRIVATE ${RAC_PINOCCHIO_PARSERS} ${RAC_PINOCCHIO_DEFAULT} ${RAC_URDFDOM_MODEL})
    get_filename_component(_rac_pin_libdir ${RAC_PINOCCHIO_PARSERS} DIRECTORY)
    set_target_properties(rac_bench_chain PROPERTIES BUILD_RPATH ${_rac_pin_libdir})
    list(APPEND _rac_run COMMAND rac_bench_chain --out ${_rac_results}/cpp_chain.json)
  else()
    message(STATUS "rac bench: rac_bench_chain skipped (needs pin and example-robot-data)")
  endif()
endif()

# rac_bench_task: the controller step of the task scenarios (Panda, UR5) and the two-link
# step (bench_task.cpp). With Pinocchio's headers and parser libraries (the pin wheel),
# the Panda step is also assembled from Pinocchio calls on the shipped URDF.
rac_bench_target(rac_bench_task bench_task.cpp "default" "")
set(_rac_shipped_panda ${PROJECT_SOURCE_DIR}/python/rac/data/robots/panda.urdf)
if(RAC_BENCH_PINOCCHIO AND RAC_PINOCCHIO_INCLUDE AND RAC_BOOST_INCLUDE)
  find_path(RAC_URDFDOM_HEADERS urdf_model/model.h HINTS ${_rac_cmeel}/include/urdfdom_headers)
  find_library(RAC_PINOCCHIO_PARSERS pinocchio_parsers HINTS ${_rac_cmeel}/lib)
  find_library(RAC_PINOCCHIO_DEFAULT pinocchio_default HINTS ${_rac_cmeel}/lib)
  find_library(RAC_URDFDOM_MODEL urdfdom_model HINTS ${_rac_cmeel}/lib)
  if(RAC_URDFDOM_HEADERS AND RAC_PINOCCHIO_PARSERS AND RAC_PINOCCHIO_DEFAULT AND RAC_URDFDOM_MODEL)
    message(STATUS "rac bench: rac_bench_task with the Pinocchio-assembled Panda step")
    target_include_directories(rac_bench_task SYSTEM PRIVATE ${RAC_PINOCCHIO_INCLUDE} ${RAC_BOOST_INCLUDE}
                               ${RAC_URDFDOM_HEADERS})
    target_compile_definitions(rac_bench_task PRIVATE RAC_BENCH_WITH_PINOCCHIO BOOST_MPL_LIMIT_LIST_SIZE=30
                               BOOST_MPL_LIMIT_VECTOR_SIZE=30 BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
                               BOOST_FUSION_INVOKE_MAX_ARITY=12 RAC_SHIPPED_PANDA_URDF="${_rac_shipped_panda}")
    target_link_libraries(rac_bench_task PRIVATE ${RAC_PINOCCHIO_PARSERS} ${RAC_PINOCCHIO_DEFAULT} ${RAC_URDFDOM_MODEL})
    get_filename_component(_rac_pin_libdir ${RAC_PINOCCHIO_PARSERS} DIRECTORY)
    set_target_properties(rac_bench_task PROPERTIES BUILD_RPATH ${_rac_pin_libdir})
  endif()
endif()
list(APPEND _rac_run COMMAND rac_bench_task --calls 262144 --out ${_rac_results}/cpp_task.json)

# The two-link group alone, against today's headers and (RAC_BENCH_REF_INCLUDE, a
# cpp/include folder of another commit, e.g. extracted by `git archive e990982
# cpp/include`) against those: same source, same flags. bench/report.py --interleave
# runs the two A B A B ... (bench/README.md, "Two-link step before and after").
rac_bench_target(rac_bench_task_two_link bench_task.cpp "two-link, this tree" "")
target_compile_definitions(rac_bench_task_two_link PRIVATE RAC_BENCH_TWO_LINK_ONLY)
set(RAC_BENCH_REF_INCLUDE "" CACHE PATH "cpp/include of a reference commit for rac_bench_task_two_link_ref")
if(RAC_BENCH_REF_INCLUDE)
  add_executable(rac_bench_task_two_link_ref bench_task.cpp)
  target_include_directories(rac_bench_task_two_link_ref BEFORE PRIVATE ${RAC_BENCH_REF_INCLUDE})
  target_include_directories(rac_bench_task_two_link_ref PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)
  target_link_libraries(rac_bench_task_two_link_ref PRIVATE Eigen3::Eigen rac_bench_provenance)
  target_compile_features(rac_bench_task_two_link_ref PRIVATE cxx_std_17)
  target_compile_definitions(rac_bench_task_two_link_ref PRIVATE RAC_BENCH_TWO_LINK_ONLY
                             RAC_BENCH_FLAGS="${_rac_bench_flags}" RAC_BENCH_VARIANT="two-link, reference headers"
                             RAC_BENCH_COMPILER="${_rac_bench_compiler}" RAC_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
                             RAC_BENCH_HEADERS="${RAC_BENCH_REF_INCLUDE}")
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(rac_bench_task_two_link_ref PRIVATE -fno-builtin-malloc -fno-builtin-calloc
                           -fno-builtin-realloc -fno-builtin-free)
  endif()
endif()

add_custom_target(rac_bench_run ${_rac_run} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                  COMMENT "Running the C++ benchmarks (JSON to bench/results/)" USES_TERMINAL)
