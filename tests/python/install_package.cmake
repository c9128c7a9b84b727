# ctest: install the Python component into a fresh prefix and render from
# the installed package alone (PYTHONPATH = the prefix's package folder).
# Arguments: BUILD_DIR, PYTHON, PACKAGE_DIR (relative to the prefix or
# absolute), WORK_DIR.
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD_DIR}" --component python
                        --prefix "${prefix}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed (${rc}):\n${out}\n${err}")
endif()
if(IS_ABSOLUTE "${PACKAGE_DIR}")
  message(STATUS "CLRENDER_PYTHON_INSTALL_DIR is absolute (${PACKAGE_DIR}); not checked")
  return()
endif()
set(packages "${prefix}/${PACKAGE_DIR}")
if(NOT EXISTS "${packages}/clrender/__init__.py")
  message(FATAL_ERROR "install did not put clrender/__init__.py in ${packages}")
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${packages}" ${PYTHON} -c
          "import clrender, os; assert clrender.__file__.startswith(os.environ['PYTHONPATH']), clrender.__file__; i = clrender.render('builtin:sphere:16', iso=[(0.5, 0.5, '#ffffff')], size=(8, 8)); assert i.shape == (8, 8, 4) and i[..., 3].max() > 0.4; print('rendered from', clrender.__file__)"
  WORKING_DIRECTORY "${WORK_DIR}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the installed package failed (${rc}):\n${out}\n${err}")
endif()
message(STATUS "${out}")
file(REMOVE_RECURSE "${WORK_DIR}")
