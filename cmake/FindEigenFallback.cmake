# Locate Eigen 3.4: the system's CMake package first (Debian libeigen3-dev), else the
# PyPI distribution cmeel-eigen, whose prefix is `cmeel.prefix` inside it: first the one
# installed beside the rac wheel (RAC_CMEEL_PREFIX_HINT, set by racConfig.cmake: no
# Python needed), then the one the Python interpreter finds.
macro(rac_find_eigen)
  find_package(Eigen3 3.4 CONFIG QUIET)
  if(NOT Eigen3_FOUND AND RAC_CMEEL_PREFIX_HINT AND EXISTS "${RAC_CMEEL_PREFIX_HINT}")
    find_package(Eigen3 3.4 CONFIG QUIET PATHS "${RAC_CMEEL_PREFIX_HINT}" NO_DEFAULT_PATH)
  endif()
  if(NOT Eigen3_FOUND)
    if(NOT Python_EXECUTABLE)
      find_package(Python COMPONENTS Interpreter QUIET)
    endif()
    if(Python_EXECUTABLE)
      execute_process(
        COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.metadata as m; print(m.distribution('cmeel-eigen').locate_file('cmeel.prefix'))"
        OUTPUT_VARIABLE _rac_cmeel_prefix OUTPUT_STRIP_TRAILING_WHITESPACE
        RESULT_VARIABLE _rac_cmeel_rc ERROR_QUIET)
      if(_rac_cmeel_rc EQUAL 0 AND EXISTS "${_rac_cmeel_prefix}")
        find_package(Eigen3 3.4 CONFIG QUIET PATHS "${_rac_cmeel_prefix}" NO_DEFAULT_PATH)
      endif()
    endif()
  endif()
  if(NOT Eigen3_FOUND)
    message(FATAL_ERROR
      "rac needs Eigen 3.4: install libeigen3-dev (apt) or `pip install cmeel-eigen`, "
      "or pass -DEigen3_DIR=<dir containing Eigen3Config.cmake>.")
  endif()
endmacro()
