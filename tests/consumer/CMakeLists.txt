# A project outside shadepipe's tree that finds the installed package and links the
# library: proves `cmake --install` + find_package(shadepipe) work for consumers.
cmake_minimum_required(VERSION 3.22)
project(shadepipe_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(shadepipe 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE shadepipe::render)
