# libFuzzer targets, one per fuzz_*.cpp: a new parser's target is one file
# (see fuzz_support.hpp) plus a seed folder corpus/<name>/. Built only with
# -DCLRENDER_BUILD_FUZZERS=ON and clang (tools/fuzz.sh does both).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CLRENDER_BUILD_FUZZERS needs clang (CXX=clang++-14)")
endif()
file(GLOB _fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source ${_fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE clrender)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
# The viewer's request rules live in the server's library (tools/serve).
target_link_libraries(fuzz_serve_request PRIVATE clrender_serve)
