# ctest: install the built project into a fresh prefix, configure and build
# examples/minimal against the installed package alone, run it and check that
# it wrote a PNG. Arguments: BUILD_DIR, SOURCE_DIR, WORK_DIR, LINK_FLAGS (a
# sanitizer build's static library needs its runtime at the example's link).
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
endfunction()

run("install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
foreach(f include/clrender/renderer.hpp bin/clrender)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "install did not put ${f} in place")
  endif()
endforeach()
# lib/ or lib/<multiarch>/, as GNUInstallDirs chose.
file(GLOB_RECURSE config "${prefix}/*/clrenderConfig.cmake")
if(NOT config)
  message(FATAL_ERROR "install did not put clrenderConfig.cmake in place")
endif()
get_filename_component(config_dir "${config}" DIRECTORY)
# No package registry, and the package from this prefix only.
run("configure the example" ${CMAKE_COMMAND} -S "${SOURCE_DIR}/examples/minimal"
    -B "${WORK_DIR}/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix}
    -Dclrender_DIR=${config_dir} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
    "-DCMAKE_EXE_LINKER_FLAGS=${LINK_FLAGS}")
run("build the example" ${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("run the example" "${WORK_DIR}/build/minimal" "${WORK_DIR}/minimal.png")

file(READ "${WORK_DIR}/minimal.png" signature LIMIT 8 HEX)
if(NOT signature STREQUAL "89504e470d0a1a0a")
  message(FATAL_ERROR "minimal.png is not a PNG (starts with ${signature})")
endif()
file(SIZE "${WORK_DIR}/minimal.png" size)
message(STATUS "example wrote minimal.png (${size} bytes)")
file(REMOVE_RECURSE "${WORK_DIR}")
