# Every part of the library is one folder of host/ (cl, render, io, scene, ...).
file(GLOB CLRENDER_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
# mpi/ is the optional library clrender_mpi (below).
list(FILTER CLRENDER_HOST_SOURCES EXCLUDE REGEX "/mpi/")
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

# clrender_mpi: MPI ranks as a clrender::Cluster (include/clrender/mpi.hpp),
# where the build finds MPI (Debian: libopenmpi-dev). A SceneSession given
# one renders over the ranks: the command, Python and the viewer under mpirun.
option(CLRENDER_WITH_MPI "build clrender_mpi when MPI is found" ON)
if(CLRENDER_WITH_MPI)
  find_package(MPI COMPONENTS C)
endif()
if(MPI_C_FOUND)
  add_library(clrender_mpi STATIC mpi/mpi_cluster.cpp)
  add_library(clrender::mpi ALIAS clrender_mpi)
  target_include_directories(clrender_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # The C API only (OpenMPI and MPICH otherwise pull in their old C++ bindings).
  target_compile_definitions(clrender_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  target_link_libraries(clrender_mpi PUBLIC clrender PRIVATE MPI::MPI_C)
  set_target_properties(clrender_mpi PROPERTIES POSITION_INDEPENDENT_CODE ON)
  message(STATUS "clrender: MPI found (${MPI_C_LIBRARIES}): clrender_mpi renders over ranks")
  set(CLRENDER_HAVE_MPI ON CACHE INTERNAL "clrender_mpi is built (tests/mpi)")
else()
  set(CLRENDER_HAVE_MPI OFF CACHE INTERNAL "clrender_mpi is built (tests/mpi)")
  message(STATUS "clrender: no MPI: everything renders in one process")
endif()
