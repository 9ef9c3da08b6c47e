# The Python package driftflow: the extension module _driftflow (pybind11) over the one
# driftflow library, and the pure-Python part beside it (driftflow/*.py, the type stubs).
# Built into build/python/driftflow, so that PYTHONPATH=build/python imports it from the build
# tree; `cmake --install` puts it in the interpreter's dist-packages (site-packages) under the
# install prefix.
# NO_EXTRAS: no link-time optimisation (it doubles the link on a 2-core machine for nothing
# measurable: the work is in libdriftflow), no stripping.
pybind11_add_module(driftflow_python MODULE NO_EXTRAS
  src/module.cpp
  src/py_errors.cpp
  src/py_options.cpp
  src/py_compensator.cpp
  src/py_functions.cpp
  src/array_io.cpp
)
set(DRIFTFLOW_PYTHON_BUILD_DIR "${PROJECT_BINARY_DIR}/python/driftflow")
set_target_properties(driftflow_python PROPERTIES
  OUTPUT_NAME _driftflow
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY "${DRIFTFLOW_PYTHON_BUILD_DIR}")
target_link_libraries(driftflow_python PRIVATE driftflow driftflow_internal TBB::tbb
                      nlohmann_json::nlohmann_json driftflow_warnings driftflow_fp)

set(DRIFTFLOW_PYTHON_FILES driftflow/__init__.py driftflow/dask.py driftflow/_driftflow.pyi
                           driftflow/py.typed)
foreach(f IN LISTS DRIFTFLOW_PYTHON_FILES)
  configure_file(${f} "${PROJECT_BINARY_DIR}/python/${f}" COPYONLY)
endforeach()

# Where the package goes under the prefix: Debian's interpreters read dist-packages, others
# site-packages; the library is found from the module's own place, whatever the prefix.
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c
          "import sys; print('dist-packages' if any(p.endswith('dist-packages') for p in sys.path) else 'site-packages')"
  OUTPUT_VARIABLE _driftflow_packages OUTPUT_STRIP_TRAILING_WHITESPACE)
set(DRIFTFLOW_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${_driftflow_packages}"
    CACHE STRING "Where `cmake --install` puts the Python package, under the prefix")
file(RELATIVE_PATH _driftflow_module_to_lib "/p/${DRIFTFLOW_PYTHON_INSTALL_DIR}/driftflow"
     "/p/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(driftflow_python PROPERTIES
  INSTALL_RPATH "$ORIGIN/${_driftflow_module_to_lib}")
install(TARGETS driftflow_python
        LIBRARY DESTINATION "${DRIFTFLOW_PYTHON_INSTALL_DIR}/driftflow" COMPONENT python)
foreach(f IN LISTS DRIFTFLOW_PYTHON_FILES)
  install(FILES ${f} DESTINATION "${DRIFTFLOW_PYTHON_INSTALL_DIR}/driftflow" COMPONENT python)
endforeach()
