find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB CLRENDER_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(clrender_test_support STATIC ${CLRENDER_TEST_SUPPORT})
target_include_directories(clrender_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(clrender_test_support PUBLIC clrender GTest::gtest)
target_compile_definitions(clrender_test_support PUBLIC
  CLRENDER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  CLRENDER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CLRENDER_CLI_PATH="$<TARGET_FILE:clrender_cli>")

# One executable per folder: unit (no device), kernel (OpenCL vs CPU
# reference), render (whole images and the properties of math.md §8).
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
target_include_directories(clrender_unit_tests PRIVATE ${TEEM_INCLUDE_DIR})
# The claims of the paper's figures (tools/claims), asserted.
target_link_libraries(clrender_render_tests PRIVATE clrender_claims_lib)
