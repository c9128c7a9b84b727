find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB CLRENDER_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(clrender_test_support STATIC ${CLRENDER_TEST_SUPPORT})
target_include_directories(clrender_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(clrender_test_support PUBLIC clrender clrender_analytic GTest::gtest)
target_compile_definitions(clrender_test_support PUBLIC
  CLRENDER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  CLRENDER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CLRENDER_CLI_PATH="$<TARGET_FILE:clrender_cli>")

# One executable per folder: unit (no device), kernel (OpenCL vs CPU
# reference), render (whole images and the properties of docs/theory.md §11).
foreach(suite unit kernel render)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/*.cpp)
  add_executable(clrender_${suite}_tests ${_sources})
  target_link_libraries(clrender_${suite}_tests PRIVATE clrender_test_support GTest::gtest_main
                        nlohmann_json::nlohmann_json)
  target_include_directories(clrender_${suite}_tests PRIVATE ${PROJECT_SOURCE_DIR}/host
                             ${PROJECT_SOURCE_DIR}/kernels)
  add_dependencies(clrender_${suite}_tests clrender_cli)
  gtest_discover_tests(clrender_${suite}_tests TEST_PREFIX "${suite}." DISCOVERY_TIMEOUT 60)
endforeach()
# The image tests read files back with OpenImageIO; the NRRD tests write with teem.
target_link_libraries(clrender_unit_tests PRIVATE PkgConfig::OIIO ${TEEM_LIBRARY})
target_compile_definitions(clrender_unit_tests PRIVATE CLRENDER_VERSION="${PROJECT_VERSION}")
target_include_directories(clrender_unit_tests PRIVATE ${TEEM_INCLUDE_DIR})
# The NIfTI tests write their files with niftilib (nifti2_io, both versions), the MetaImage tests
# compress with zlib, the DICOM tests write with GDCM (support/dicom_writer).
target_include_directories(clrender_unit_tests PRIVATE ${NIFTI2_INCLUDE_DIR})
target_link_libraries(clrender_unit_tests PRIVATE ${NIFTI2_LIBRARY} ${NIFTI_ZNZ_LIBRARY}
                      ZLIB::ZLIB)
target_include_directories(clrender_test_support SYSTEM PRIVATE ${GDCM_INCLUDE_DIR})
target_link_libraries(clrender_test_support PRIVATE ${GDCM_LIBRARIES})
# The seeds of tests/fuzz/fuzz_dicom.cpp, written with the test support's
# GDCM writer (not a test; run by hand).
add_executable(make_dicom_seeds ${PROJECT_SOURCE_DIR}/tests/fuzz/make_dicom_seeds.cpp)
target_link_libraries(make_dicom_seeds PRIVATE clrender_test_support)
# Real volumes from tools/fetch_sample_data.sh (tests skip when absent).
target_compile_definitions(clrender_unit_tests PRIVATE
  CLRENDER_SAMPLE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
# The CLI tests read images and their metadata back with OpenImageIO.
target_link_libraries(clrender_render_tests PRIVATE PkgConfig::OIIO)
# The project explains itself: no file points at notes outside the repository
# (tools/check_self_contained.sh; needs no build).
add_test(NAME unit.SelfContained
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check_self_contained.sh ${PROJECT_SOURCE_DIR})

# The installable library (cmake/install.cmake): the public headers stand
# alone, and an installed package builds and runs examples/minimal.
add_test(NAME package.public_headers_stand_alone
         COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER}
                 -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include
                 "-DGLM_DIRS=$<TARGET_PROPERTY:glm::glm,INTERFACE_INCLUDE_DIRECTORIES>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check_public_headers.cmake)
add_test(NAME package.install_and_build_example
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_install_test
                 "-DLINK_FLAGS=$<$<BOOL:${CLRENDER_SANITIZE}>:-fsanitize=address,undefined>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/install_and_build_example.cmake)
set_tests_properties(package.install_and_build_example PROPERTIES TIMEOUT 600)
# The claims of the paper's figures (tools/claims), asserted.
target_link_libraries(clrender_render_tests PRIVATE clrender_claims_lib)
# The viewer (`clrender serve`): its request rules and server in C++
# (tests/serve, with the server's library), and the page in a real headless
# Chromium (tests/browser; skipped, saying why, without chromium,
# chromium-driver or python3-selenium: Debian's, so /usr/bin/python3).
file(GLOB _serve_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/serve/*.cpp)
add_executable(clrender_serve_tests ${_serve_sources})
target_link_libraries(clrender_serve_tests PRIVATE clrender_serve clrender_test_support
                      GTest::gtest_main PkgConfig::OIIO)
add_dependencies(clrender_serve_tests clrender_cli)
gtest_discover_tests(clrender_serve_tests TEST_PREFIX "serve." DISCOVERY_TIMEOUT 60)
find_program(CLRENDER_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(CLRENDER_SYSTEM_PYTHON)
  add_test(NAME browser.ViewerInHeadlessChromium
           COMMAND ${CLRENDER_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/test_viewer.py
                   $<TARGET_FILE:clrender_cli> ${CMAKE_CURRENT_BINARY_DIR}/viewer_screenshot.png)
  set_tests_properties(browser.ViewerInHeadlessChromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
# mpirun -np N clrender (tests/mpi): a real mpirun, oversubscribed, as root
# in CI; the system Python's numpy and OpenImageIO read the images.
if(CLRENDER_HAVE_MPI AND CLRENDER_SYSTEM_PYTHON)
  set(_mpi_tests test_mpi)
  # The session over ranks from Python and the viewer needs the module.
  if(TARGET clrender_python)
    list(APPEND _mpi_tests test_mpi_session)
  endif()
  foreach(_name IN LISTS _mpi_tests)
    add_test(NAME mpi.${_name}
             COMMAND ${CLRENDER_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                     --rootdir=${CMAKE_CURRENT_SOURCE_DIR}/mpi
                     ${CMAKE_CURRENT_SOURCE_DIR}/mpi/${_name}.py)
    set_tests_properties(mpi.${_name} PROPERTIES TIMEOUT 900 ENVIRONMENT
                         "CLRENDER_CLI=$<TARGET_FILE:clrender_cli>;MPIRUN=${MPIEXEC_EXECUTABLE};PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  endforeach()
endif()
# The Python module's tests (tests/python), when the module is built.
if(TARGET clrender_python)
  add_subdirectory(python)
endif()
