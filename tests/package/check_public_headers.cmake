# ctest: every public header compiles on its own, and neither it nor anything
# it includes comes from OpenCL, OpenImageIO or the other private
# dependencies. Arguments: CXX, INCLUDE_DIR, GLM_DIRS (;-list, may be empty).
file(GLOB headers "${INCLUDE_DIR}/clrender/*.hpp")
list(LENGTH headers count)
if(count LESS 5)
  message(FATAL_ERROR "found only ${count} public headers in ${INCLUDE_DIR}/clrender")
endif()
set(flags -std=c++17 -fsyntax-only -x c++ -I${INCLUDE_DIR})
foreach(dir ${GLM_DIRS})
  list(APPEND flags -I${dir})
endforeach()
set(forbidden "CL/|OpenCL|opencl|OpenImageIO|nlohmann|CLI/|teem|nifti|zlib\\.h|itk|metaImage")
foreach(header ${headers})
  # -H lists every header that the compile opens, one per line on stderr.
  execute_process(COMMAND ${CXX} ${flags} -H "${header}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE includes)
  get_filename_component(name "${header}" NAME)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name} does not compile on its own:\n${includes}")
  endif()
  string(REGEX MATCHALL "[^\n]*(${forbidden})[^\n]*" bad "${includes}")
  if(bad)
    message(FATAL_ERROR "${name} pulls in a private dependency:\n${bad}")
  endif()
endforeach()
message(STATUS "${count} public headers compile alone without private dependencies")
