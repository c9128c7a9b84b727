# Builds against an installed clrender:
#   cmake -S examples/minimal -B build-minimal -DCMAKE_PREFIX_PATH=/where/it/is
cmake_minimum_required(VERSION 3.20)
project(clrender_minimal LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(clrender 0.1 REQUIRED)
add_executable(minimal main.cpp)
target_link_libraries(minimal PRIVATE clrender::clrender)
