cmake_minimum_required(VERSION 3.20)
project(clrender VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CLRENDER_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CLRENDER_BUILD_BENCH "Build the Google Benchmark kernel benchmarks" ON)
option(CLRENDER_SANITIZE "Build host code with AddressSanitizer and UBSan" OFF)
option(CLRENDER_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
# Off in sanitized builds: an instrumented module needs the sanitizer
# runtime preloaded into the interpreter.
if(CLRENDER_SANITIZE OR CLRENDER_BUILD_FUZZERS)
  set(_clrender_python_default OFF)
else()
  set(_clrender_python_default ON)
endif()
option(CLRENDER_BUILD_PYTHON "Build the Python module (python/) when Python 3 and pybind11 are found"
       ${_clrender_python_default})

# Everything comes from the system (Debian packages); nothing is downloaded.
find_package(OpenCL 1.2 REQUIRED)
find_package(glm REQUIRED)
# OpenImageIO's CMake package on Debian 12 names OpenCV include folders that
# exist only with libopencv-dev installed; its pkg-config file does not.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem REQUIRED)
# NIfTI-1 and NIfTI-2 through niftilib's nifti2_io (libnifti2-dev: nifti2.h,
# libnifti2; its nifti2_io.h comes with libniftiio-dev, a dependency). Not
# libniftiio, the NIfTI-1-only library: it exports the same symbol names,
# so nothing in a program may link both. MetaImage is clrender's own parser
# (zlib for compressed data).
find_path(NIFTI2_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
# DICOM through GDCM (libgdcm-dev). Its CMake package on Debian 12 names the
# command-line tools of libgdcm-tools and warns at length without them, so
# the headers and libraries are found directly: MSFF (images, readers),
# DSED (data sets), Common, whose symbols the reader uses.
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
find_library(GDCM_MSFF_LIBRARY gdcmMSFF REQUIRED)
find_library(GDCM_DSED_LIBRARY gdcmDSED REQUIRED)
find_library(GDCM_COMMON_LIBRARY gdcmCommon REQUIRED)
set(GDCM_LIBRARIES ${GDCM_MSFF_LIBRARY} ${GDCM_DSED_LIBRARY} ${GDCM_COMMON_LIBRARY})

add_compile_options(-Wall -Wextra)
if(CLRENDER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CLRENDER_BUILD_FUZZERS)
  # Coverage instrumentation everywhere; the fuzzer's main only in the targets.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(kernels)
add_subdirectory(host)
add_subdirectory(tools)
if(CLRENDER_BUILD_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/install.cmake)

if(CLRENDER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CLRENDER_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
