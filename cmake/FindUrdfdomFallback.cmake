# Locate urdfdom for the optional component rac::urdf (rac/chain/urdf_loader.hpp): the
# system's CMake package first (Debian liburdfdom-dev), else the PyPI distributions
# cmeel-urdfdom + cmeel-urdfdom-headers, whose prefix is `cmeel.prefix` inside them (the
# one beside the rac wheel, RAC_CMEEL_PREFIX_HINT, then the one the Python interpreter
# finds), and console_bridge beside it. Sets urdfdom_FOUND; never fails (the component is
# optional).
macro(rac_find_urdfdom)
  find_package(urdfdom CONFIG QUIET)
  if(NOT urdfdom_FOUND)
    set(_rac_urdf_prefixes "")
    if(RAC_CMEEL_PREFIX_HINT AND EXISTS "${RAC_CMEEL_PREFIX_HINT}")
      list(APPEND _rac_urdf_prefixes "${RAC_CMEEL_PREFIX_HINT}")
    endif()
    if(NOT Python_EXECUTABLE)
      find_package(Python COMPONENTS Interpreter QUIET)
    endif()
    if(Python_EXECUTABLE)
      execute_process(
        COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.metadata as m; print(m.distribution('cmeel-urdfdom').locate_file('cmeel.prefix'))"
        OUTPUT_VARIABLE _rac_urdf_prefix OUTPUT_STRIP_TRAILING_WHITESPACE
        RESULT_VARIABLE _rac_urdf_rc ERROR_QUIET)
      if(_rac_urdf_rc EQUAL 0 AND EXISTS "${_rac_urdf_prefix}")
        list(APPEND _rac_urdf_prefixes "${_rac_urdf_prefix}")
      endif()
    endif()
    foreach(_p IN LISTS _rac_urdf_prefixes)
      if(NOT urdfdom_FOUND AND EXISTS "${_p}/lib/urdfdom_headers/cmake")
        find_package(urdfdom_headers CONFIG QUIET PATHS "${_p}" NO_DEFAULT_PATH)
        if(urdfdom_headers_FOUND)
          find_package(urdfdom CONFIG QUIET PATHS "${_p}" NO_DEFAULT_PATH)
        endif()
      endif()
    endforeach()
  endif()
  # The loader reads urdfdom's errors through console_bridge (urdfdom's own logger, a
  # dependency of every urdfdom): linked directly, since urdfdom links it privately.
  if(urdfdom_FOUND AND NOT TARGET console_bridge::console_bridge)
    get_filename_component(_rac_urdf_root "${urdfdom_DIR}/../../.." ABSOLUTE)
    find_package(console_bridge CONFIG QUIET HINTS "${_rac_urdf_root}" ${_rac_urdf_prefixes})
    if(NOT TARGET console_bridge::console_bridge)
      message(STATUS "rac: urdfdom found without console_bridge: rac::urdf not configured")
      set(urdfdom_FOUND FALSE)
    endif()
  endif()
endmacro()
