# The Python extension rac._core (included from the top-level CMakeLists.txt).
#
# Why a folder of its own: when `pip install .` runs in a new isolated build environment,
# scikit-build-core clears the CMake cache and deletes the top-level build/<tag>/CMakeFiles
# ("New isolated environment ... clearing cache"), where the objects of a target defined
# at the top level live. The objects of a target defined here live in
# build/<tag>/python/src/CMakeFiles, which it leaves alone: with the include paths mirrored
# (cmake/MirrorIncludes.cmake) the command lines and headers are unchanged, and Ninja
# reuses every object of the previous install.
pybind11_add_module(_core MODULE bindings.cpp bind_study.cpp bind_chain.cpp bind_task.cpp)
target_link_libraries(_core PRIVATE rac::rac)
install(TARGETS _core DESTINATION rac)
