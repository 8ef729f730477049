# C++ benchmarks (built with -DRAC_BUILD_BENCH=ON). Nothing here is a test: the
# figures are written to JSON (bench/results/) and read by people, never asserted.
#
#   rac_bench_latency         default flags of the build type (what users get)
#   rac_bench_latency_native  the same with -march=native (RAC_BENCH_NATIVE, default ON)
#   rac_bench_pinocchio       Pinocchio's M, C, G, regressor in C++ (only if pinocchio is found)
#   target rac_bench_run      runs them and writes bench/results/cpp_*.json
include(CheckCXXCompilerFlag)

option(RAC_BENCH_NATIVE "Also build the benchmarks with -march=native" ON)
option(RAC_BENCH_PINOCCHIO "Build the Pinocchio C++ peer benchmark if pinocchio is found" ON)

string(TOUPPER "${CMAKE_BUILD_TYPE}" _rac_bt)
set(_rac_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_rac_bt}} -std=c++17")
string(STRIP "${_rac_bench_flags}" _rac_bench_flags)
set(_rac_results ${CMAKE_CURRENT_SOURCE_DIR}/results)

function(rac_bench_target name source variant extra_flags)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE rac::rac)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)  # alloc_count.hpp
  target_compile_features(${name} PRIVATE cxx_std_17)
  set(_f "${_rac_bench_flags}")
  if(extra_flags)
    target_compile_options(${name} PRIVATE ${extra_flags})
    string(REPLACE ";" " " _e "${extra_flags}")
    set(_f "${_f} ${_e}")
  endif()
  target_compile_definitions(${name} PRIVATE RAC_BENCH_FLAGS="${_f}" RAC_BENCH_VARIANT="${variant}")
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

add_custom_target(rac_bench_run ${_rac_run} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                  COMMENT "Running the C++ benchmarks (JSON to bench/results/)" USES_TERMINAL)
