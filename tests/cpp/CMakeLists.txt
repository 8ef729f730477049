# C++ tests: one executable per area (each Eigen TU is slow to compile), no framework;
# tests/cpp/check.hpp provides the CHECK macros. Each test returns nonzero on failure.

# Sanitizers (docs/faults.md): -DRAC_SANITIZE=address,undefined builds every test with
# -fsanitize=<list> (gcc or clang); UBSan reports abort the test. Tests that interpose
# malloc (test_no_alloc) skip themselves under ASan (exit code 77, CTest "skipped").
set(RAC_SANITIZE "" CACHE STRING "Sanitizers for the C++ tests, e.g. address,undefined (empty: none)")
if(RAC_SANITIZE)
  add_compile_options(-fsanitize=${RAC_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all -g1)
  add_link_options(-fsanitize=${RAC_SANITIZE})
endif()
set(RAC_CPP_TESTS test_model test_plant test_controller test_simulation test_no_alloc)
# The serial-chain core (rac/chain/): identities, base parameters and plant, allocations.
list(APPEND RAC_CPP_TESTS test_chain test_chain_plant test_chain_alloc)
foreach(name IN LISTS RAC_CPP_TESTS)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE rac::rac)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${name} PRIVATE -Wall -Wextra)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300)
endforeach()

# Task-space controller on any arm (issue 10): each includes alloc_count.hpp.
set(RAC_TASK_TESTS test_task_two_link test_task_chain test_task_scenarios)
# rac/chain/link_torques.hpp and the load identifier built on it (old-vs-new on panda_payload).
list(APPEND RAC_TASK_TESTS test_link_torques)
# rac/chain/aba.hpp's revolute-about-z path beside the general one (and its allocations).
list(APPEND RAC_TASK_TESTS test_aba_fast)
# The joint count chosen at run time (N = kDynamicJoints) against fixed N, and its allocations.
list(APPEND RAC_TASK_TESTS test_chain_dynamic)
foreach(name IN LISTS RAC_TASK_TESTS)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE rac::rac)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${name} PRIVATE -Wall -Wextra -fno-builtin-malloc -fno-builtin-calloc
                                           -fno-builtin-realloc -fno-builtin-free)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300)
endforeach()
# test_chain_dynamic's closed loops: a second translation unit (the halves compile in parallel).
target_sources(test_chain_dynamic PRIVATE test_chain_dynamic_loops.cpp)

# test_no_alloc defines malloc/calloc/realloc/free itself (glibc interposition):
# keep the compiler from treating them as builtins it may elide.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(test_no_alloc PRIVATE -fno-builtin-malloc -fno-builtin-calloc -fno-builtin-realloc
                                               -fno-builtin-free)
  target_compile_options(test_chain_alloc PRIVATE -fno-builtin-malloc -fno-builtin-calloc -fno-builtin-realloc
                                                  -fno-builtin-free)
endif()

# Faults and bad input (issue 13, docs/faults.md): the fault policies and bounds, and a
# seeded random driver over configurations and inputs (a short pass here; the long run
# is `fuzz_controller --configs 10000 --steps 1000`). fuzz_controller counts allocations
# with alloc_count.hpp except under ASan.
add_executable(test_faults test_faults.cpp)
add_executable(fuzz_controller fuzz_controller.cpp)
foreach(name test_faults fuzz_controller)
  target_link_libraries(${name} PRIVATE rac::rac)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${name} PRIVATE -Wall -Wextra)
  endif()
endforeach()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(fuzz_controller PRIVATE -fno-builtin-malloc -fno-builtin-calloc -fno-builtin-realloc
                                                 -fno-builtin-free)
endif()
add_test(NAME test_faults COMMAND test_faults)
add_test(NAME fuzz_controller_short COMMAND fuzz_controller --configs 400 --steps 1500 --seed 20101)
set_tests_properties(test_faults fuzz_controller_short PROPERTIES TIMEOUT 300)
# The N-joint surface (issue 22): broken descriptions, the chain algorithms at hostile
# states, the load identifier fed bad samples, random closed loops (kDynamicJoints); a
# short pass here, the long run in docs/faults.md. Counts allocations except under ASan.
add_executable(fuzz_chain fuzz_chain.cpp)
target_link_libraries(fuzz_chain PRIVATE rac::rac)
target_include_directories(fuzz_chain PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(fuzz_chain PRIVATE -Wall -Wextra -fno-builtin-malloc -fno-builtin-calloc
                                            -fno-builtin-realloc -fno-builtin-free)
endif()
add_test(NAME fuzz_chain_short COMMAND fuzz_chain --descriptions 300 --states 20 --identifier 20 --loops 16 --seed 22)
set_tests_properties(fuzz_chain_short PROPERTIES TIMEOUT 300)
set_tests_properties(test_no_alloc PROPERTIES SKIP_RETURN_CODE 77)

# Estimators of rac/adaptation/ (issue 11, docs/adaptation.md); counts allocations with
# alloc_count.hpp.
add_executable(test_adaptation test_adaptation.cpp)
target_link_libraries(test_adaptation PRIVATE rac::rac)
target_include_directories(test_adaptation PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(test_adaptation PRIVATE -Wall -Wextra -fno-builtin-malloc -fno-builtin-calloc
                                                 -fno-builtin-realloc -fno-builtin-free)
endif()
add_test(NAME test_adaptation COMMAND test_adaptation)
set_tests_properties(test_adaptation PROPERTIES TIMEOUT 300)

# The C++ URDF loader (component rac::urdf, rac/chain/urdf_loader.hpp): built only where
# urdfdom was found (tests/python/test_urdf_cpp.py also compares it with the Python loader).
if(TARGET rac::urdf)
  add_executable(test_urdf_loader test_urdf_loader.cpp)
  target_link_libraries(test_urdf_loader PRIVATE rac::urdf)
  target_include_directories(test_urdf_loader PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_urdf_loader PRIVATE RAC_ROBOTS_DIR="${rac_SOURCE_DIR}/python/rac/data/robots")
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(test_urdf_loader PRIVATE -Wall -Wextra)
  endif()
  add_test(NAME test_urdf_loader COMMAND test_urdf_loader)
  set_tests_properties(test_urdf_loader PROPERTIES TIMEOUT 300)
endif()
