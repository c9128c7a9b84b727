# The Python module (docs/python.md): pybind11 from Debian (pybind11-dev)
# and the interpreter's headers (python3-dev); numpy at run time. Built
# into ${PROJECT_BINARY_DIR}/python/clrender, so that
# PYTHONPATH=build/python python3 -c "import clrender" works in the build
# tree; `cmake --install` puts the package in CLRENDER_PYTHON_INSTALL_DIR
# under the prefix (component "python").

# The interpreter: Python3_EXECUTABLE if given, else the first python3 on
# PATH that imports numpy (a pyenv or virtualenv python3 ahead of Debian's
# on PATH may lack it, and the module is built for one interpreter).
if(NOT Python3_EXECUTABLE)
  string(REPLACE ":" ";" _clrender_path "$ENV{PATH}")
  foreach(_dir IN LISTS _clrender_path)
    if(EXISTS "${_dir}/python3")
      execute_process(COMMAND "${_dir}/python3" -c "import numpy"
                      RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(Python3_EXECUTABLE "${_dir}/python3" CACHE FILEPATH "Python interpreter of the module")
        break()
      endif()
    endif()
  endforeach()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  # pybind11 uses the interpreter found above (its FindPython mode).
  find_package(pybind11 2.6 CONFIG)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "clrender: Python module not built (needs python3-dev and pybind11-dev; "
                 "tools/install_deps.sh installs them)")
  return()
endif()
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy"
                RESULT_VARIABLE _numpy_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT _numpy_rc EQUAL 0)
  message(WARNING "clrender: ${Python3_EXECUTABLE} has no numpy (python3-numpy); the module "
                  "builds but cannot be imported")
endif()
message(STATUS "clrender: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")

# The static library goes into a shared module.
set_target_properties(clrender PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(CLRENDER_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/clrender)
# NO_EXTRAS: no link-time optimisation (slow on small machines, nothing to gain
# for a thin binding).
pybind11_add_module(clrender_python MODULE NO_EXTRAS clrender_module.cpp)
target_link_libraries(clrender_python PRIVATE clrender)
# Under mpirun a script renders over the ranks (clrender_mpi).
if(CLRENDER_HAVE_MPI)
  target_link_libraries(clrender_python PRIVATE clrender_mpi)
  target_compile_definitions(clrender_python PRIVATE CLRENDER_MPI=1)
endif()
target_compile_definitions(clrender_python PRIVATE CLRENDER_VERSION="${PROJECT_VERSION}")
set_target_properties(clrender_python PROPERTIES OUTPUT_NAME _clrender
                      LIBRARY_OUTPUT_DIRECTORY ${CLRENDER_PYTHON_DIR})
# The pure-Python part, copied beside it (a change re-runs the copy).
file(GLOB CLRENDER_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/clrender/*.py)
foreach(_source IN LISTS CLRENDER_PYTHON_SOURCES)
  get_filename_component(_name "${_source}" NAME)
  configure_file("${_source}" "${CLRENDER_PYTHON_DIR}/${_name}" COPYONLY)
endforeach()

# Under the prefix: lib/pythonX.Y/dist-packages for Debian's interpreter
# (the default prefix /usr/local is then on its sys.path), site-packages
# for others.
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c
          "import sysconfig; print('dist-packages' if sysconfig.get_path('platlib').endswith('dist-packages') else 'site-packages')"
  OUTPUT_VARIABLE _packages OUTPUT_STRIP_TRAILING_WHITESPACE)
set(CLRENDER_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${_packages}"
    CACHE STRING "Where the Python package goes, relative to the install prefix (or absolute)")
install(TARGETS clrender_python LIBRARY DESTINATION ${CLRENDER_PYTHON_INSTALL_DIR}/clrender
        COMPONENT python)
install(FILES ${CLRENDER_PYTHON_SOURCES} DESTINATION ${CLRENDER_PYTHON_INSTALL_DIR}/clrender
        COMPONENT python)
set(CLRENDER_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
