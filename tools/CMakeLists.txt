add_executable(clrender_cli clrender/main.cpp)
set_target_properties(clrender_cli PROPERTIES OUTPUT_NAME clrender)
target_link_libraries(clrender_cli PRIVATE clrender CLI11::CLI11 nlohmann_json::nlohmann_json)

if(CLRENDER_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  find_package(Threads REQUIRED)
  file(GLOB CLRENDER_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  add_executable(clrender_bench ${CLRENDER_BENCH_SOURCES})
  target_link_libraries(clrender_bench PRIVATE clrender benchmark::benchmark Threads::Threads)
  target_include_directories(clrender_bench PRIVATE ${PROJECT_SOURCE_DIR}/host
                             ${PROJECT_SOURCE_DIR}/kernels)
  # The native reference loop, built for this machine.
  set_source_files_properties(bench/native_march.cpp PROPERTIES
                              COMPILE_OPTIONS "-O3;-march=native")
endif()

# The paper's claims as measurements: one library for the clrender_claims
# command (run by tools/gallery.sh) and the render tests that assert them.
add_library(clrender_claims_lib STATIC claims/claims.cpp)
target_include_directories(clrender_claims_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/claims
                           PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(clrender_claims_lib PUBLIC clrender)
add_executable(clrender_claims claims/main.cpp)
target_link_libraries(clrender_claims PRIVATE clrender_claims_lib CLI11::CLI11
                      nlohmann_json::nlohmann_json)
