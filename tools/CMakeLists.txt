add_executable(clrender_cli clrender/main.cpp)
set_target_properties(clrender_cli PROPERTIES OUTPUT_NAME clrender)
target_link_libraries(clrender_cli PRIVATE clrender CLI11::CLI11 nlohmann_json::nlohmann_json)
# mpirun -np N clrender [serve]: sort-last over N ranks (docs/scaling.md)
# through clrender_mpi, where the build has it.
if(CLRENDER_HAVE_MPI)
  target_link_libraries(clrender_cli PRIVATE clrender_mpi)
  target_compile_definitions(clrender_cli PRIVATE CLRENDER_MPI=1)
endif()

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

# Closed-form answers (tools/analytic) shared by the claims and the tests,
# which both depend on it: claims never reach into tests/.
add_library(clrender_analytic INTERFACE)
target_include_directories(clrender_analytic INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/analytic)
target_link_libraries(clrender_analytic INTERFACE clrender)

# The paper's claims as measurements: one library for the clrender_claims
# command (run by tools/gallery.sh) and the render tests that assert them.
add_library(clrender_claims_lib STATIC claims/claims.cpp)
target_include_directories(clrender_claims_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/claims)
target_link_libraries(clrender_claims_lib PUBLIC clrender PRIVATE clrender_analytic)
# The measured scenes are the gallery's scene files, read through the library.
target_compile_definitions(clrender_claims_lib PRIVATE
  CLRENDER_GALLERY_SCENES="${CMAKE_CURRENT_SOURCE_DIR}/gallery/scenes")
add_executable(clrender_claims claims/main.cpp)
target_link_libraries(clrender_claims PRIVATE clrender_claims_lib CLI11::CLI11
                      nlohmann_json::nlohmann_json)

# The browser viewer (`clrender serve`, docs/viewer.md): its server as a
# library that the CLI and the tests link, over header-only Boost.Beast and
# Asio; its page (serve/www) embedded at build time as the kernels are.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
file(GLOB CLRENDER_WWW_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/serve/www/*)
list(SORT CLRENDER_WWW_FILES)
string(REPLACE ";" "|" _www "${CLRENDER_WWW_FILES}")
set(CLRENDER_EMBEDDED_WWW ${CMAKE_CURRENT_BINARY_DIR}/embedded_www.cpp)
add_custom_command(
  OUTPUT ${CLRENDER_EMBEDDED_WWW}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CLRENDER_EMBEDDED_WWW} "-DFILES=${_www}"
          -DHEADER=embedded_assets.hpp -DNAMESPACE=clrender::serve::assets
          -DFUNCTION=embedded_www_files -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${CLRENDER_WWW_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the viewer's page"
  VERBATIM)
add_library(clrender_serve STATIC serve/server.cpp serve/routes.cpp serve/render_worker.cpp
            ${CLRENDER_EMBEDDED_WWW})
target_include_directories(clrender_serve PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/serve)
target_link_libraries(clrender_serve PUBLIC clrender Boost::headers Threads::Threads
                      nlohmann_json::nlohmann_json)
target_link_libraries(clrender_cli PRIVATE clrender_serve)
# The viewer's end-to-end speed (not a test; docs/viewer.md, "Speed").
add_executable(clrender_viewer_bench serve/bench_viewer.cpp)
target_link_libraries(clrender_viewer_bench PRIVATE clrender_serve)
target_compile_definitions(clrender_viewer_bench PRIVATE
  CLRENDER_CLI_PATH="$<TARGET_FILE:clrender_cli>")
add_dependencies(clrender_viewer_bench clrender_cli)
