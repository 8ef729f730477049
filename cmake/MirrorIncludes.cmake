# rac_mirror_includes(<imported target> <name>): copy the target's include directories
# into the build tree and point the target there.
#
# Why: `pip install .` builds in an isolated environment under a new temporary folder
# each time (/tmp/pip-build-env-XXXX), so the include paths of pybind11 and of the
# cmeel-eigen headers change from one build to the next. Ninja sees a new command line
# (and dependencies in a folder that no longer exists) and recompiles every unit even
# when nothing changed. The mirror has a stable path, and `copy_directory_if_different`
# rewrites only files whose contents changed, so their timestamps stay: a second
# `pip install` right after the first reuses the whole build (build-dir in
# pyproject.toml). A change of the package's version clears the mirror first.
function(rac_mirror_includes target name version)
  if(CMAKE_VERSION VERSION_LESS 3.26 OR NOT TARGET ${target})
    return()  # copy_directory_if_different needs CMake 3.26; the build still works, it is just not reused
  endif()
  get_target_property(_dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dirs)
    return()
  endif()
  set(_root "${CMAKE_BINARY_DIR}/include-mirror/${name}")
  set(_stamp "${_root}.version")
  if(EXISTS "${_stamp}")
    file(READ "${_stamp}" _old)
    if(NOT _old STREQUAL "${version}")
      file(REMOVE_RECURSE "${_root}")
    endif()
  endif()
  set(_new "")
  set(_i 0)
  foreach(_d IN LISTS _dirs)
    if(IS_DIRECTORY "${_d}")
      set(_dst "${_root}/${_i}")
      execute_process(COMMAND "${CMAKE_COMMAND}" -E copy_directory_if_different "${_d}" "${_dst}"
                      RESULT_VARIABLE _rc)
      if(_rc EQUAL 0)
        list(APPEND _new "${_dst}")
      else()
        list(APPEND _new "${_d}")
      endif()
    else()
      list(APPEND _new "${_d}")
    endif()
    math(EXPR _i "${_i} + 1")
  endforeach()
  file(WRITE "${_stamp}" "${version}")
  set_property(TARGET ${target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES "${_new}")
endfunction()
