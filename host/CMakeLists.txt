# Every part of the library is one folder of host/ (cl, render, io, scene, ...).
file(GLOB CLRENDER_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
set_source_files_properties(${CLRENDER_EMBEDDED_KERNELS} PROPERTIES GENERATED TRUE)
add_library(clrender STATIC ${CLRENDER_HOST_SOURCES} ${CLRENDER_EMBEDDED_KERNELS})
add_library(clrender::clrender ALIAS clrender)
add_dependencies(clrender clrender_kernels)
target_include_directories(clrender
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/kernels ${TEEM_INCLUDE_DIR}
          ${NIFTI2_INCLUDE_DIR})
# GDCM's headers warn under clang (-Wdeprecated-copy); they are not ours.
target_include_directories(clrender SYSTEM PRIVATE ${GDCM_INCLUDE_DIR})
target_compile_definitions(clrender PRIVATE
  CLRENDER_SOURCE_KERNEL_DIR="${PROJECT_SOURCE_DIR}/kernels"
  CLRENDER_VERSION="${PROJECT_VERSION}")
target_link_libraries(clrender
  PUBLIC glm::glm
  PRIVATE OpenCL::OpenCL PkgConfig::OIIO $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
          ${TEEM_LIBRARY} ${NIFTI2_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ${GDCM_LIBRARIES}
          ZLIB::ZLIB Threads::Threads)
