# Finds what the Python package needs and sets DRIFTFLOW_PYTHON: ON when it can be built
# (given -DDRIFTFLOW_PYTHON=ON, a missing part is an error; OFF skips the search).
set(_driftflow_python_default ON)
if(DRIFTFLOW_SANITIZE OR DRIFTFLOW_FUZZ)
  set(_driftflow_python_default OFF)
endif()
if(DEFINED DRIFTFLOW_PYTHON AND NOT DRIFTFLOW_PYTHON)
  return()
endif()

# The interpreter: the first python3 that has numpy, which the package needs. The first on
# PATH may be one without (a version manager's), while Debian's /usr/bin/python3 has
# python3-numpy.
if(NOT Python3_EXECUTABLE)
  find_program(_driftflow_path_python NAMES python3 NO_CACHE)
  foreach(candidate IN ITEMS "${_driftflow_path_python}" /usr/bin/python3)
    if(candidate AND EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import numpy" RESULT_VARIABLE _driftflow_numpy
                      OUTPUT_QUIET ERROR_QUIET)
      if(_driftflow_numpy EQUAL 0)
        set(Python3_EXECUTABLE "${candidate}" CACHE FILEPATH "The Python of the package")
        break()
      endif()
    endif()
  endforeach()
endif()

set(_driftflow_python_missing "")
if(NOT Python3_EXECUTABLE)
  set(_driftflow_python_missing "an interpreter with numpy (python3-numpy)")
else()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(NOT Python3_Development.Module_FOUND)
    set(_driftflow_python_missing "Python's headers (python3-dev)")
  else()
    find_package(pybind11 2.6 CONFIG QUIET)
    if(NOT pybind11_FOUND)
      set(_driftflow_python_missing "pybind11 (pybind11-dev)")
    endif()
  endif()
endif()

if(_driftflow_python_missing)
  if(DRIFTFLOW_PYTHON)
    message(FATAL_ERROR "DRIFTFLOW_PYTHON is ON, but ${_driftflow_python_missing} is missing")
  endif()
  message(STATUS "The Python package is not built: ${_driftflow_python_missing} is missing")
  set(DRIFTFLOW_PYTHON OFF)  # not cached: found on the next configure once installed
  return()
endif()
if(NOT DEFINED DRIFTFLOW_PYTHON)
  set(DRIFTFLOW_PYTHON ${_driftflow_python_default} CACHE BOOL
      "Build the Python package (bindings/python)")
endif()
if(DRIFTFLOW_PYTHON)
  message(STATUS "The Python package is built for ${Python3_EXECUTABLE} (${Python3_VERSION})")
endif()
