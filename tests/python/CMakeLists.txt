# The Python module's tests: one ctest per pytest file (python.test_NAME),
# run by the interpreter the module was built for, against the build tree's
# module and clrender command.
file(GLOB CLRENDER_PYTEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
set(_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "CLRENDER_CLI=$<TARGET_FILE:clrender_cli>"
         "CLRENDER_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
foreach(_file IN LISTS CLRENDER_PYTEST_FILES)
  get_filename_component(_name "${_file}" NAME_WE)
  add_test(NAME python.${_name}
           COMMAND ${CLRENDER_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   --rootdir=${CMAKE_CURRENT_SOURCE_DIR} ${_file}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.${_name} PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 600)
endforeach()
# `cmake --install --component python` into a fresh prefix gives an
# importable package that renders.
add_test(NAME python.installed_package_imports_and_renders
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DPYTHON=${CLRENDER_PYTHON_EXECUTABLE}
                 -DPACKAGE_DIR=${CLRENDER_PYTHON_INSTALL_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_package.cmake)
