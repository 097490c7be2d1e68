cmake_minimum_required(VERSION 3.22)
project(shadepipe VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SHADEPIPE_BUILD_TESTS "Build the test suite" ON)
option(SHADEPIPE_BUILD_BENCH "Build the benchmarks" ON)
option(SHADEPIPE_WERROR "Treat warnings as errors" ON)
option(SHADEPIPE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SHADEPIPE_WITH_OSMESA "Build the OSMesa backend when libOSMesa is found" ON)
# OpenImageIO (EXR/TIFF output, reading EXR/TIFF/JPEG references) is built as a module that
# workers load on first need (render/src/oiio/); OFF, or not found: those formats answer
# unsupported_format.
option(SHADEPIPE_WITH_OIIO "Build the OpenImageIO codec module when OpenImageIO is found" ON)
option(SHADEPIPE_FUZZ "Build the libFuzzer targets in fuzz/ (clang, with SHADEPIPE_SANITIZE)" OFF)
if(SHADEPIPE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SHADEPIPE_FUZZ needs clang's libFuzzer, but the C++ compiler is "
                        "${CMAKE_CXX_COMPILER_ID}: configure with CC=clang CXX=clang++ "
                        "(Debian: apt-get install clang libclang-rt-dev)")
  endif()
  if(NOT SHADEPIPE_SANITIZE)
    message(FATAL_ERROR "SHADEPIPE_FUZZ needs -DSHADEPIPE_SANITIZE=ON: the fuzzers run under "
                        "ASan + UBSan, and the coverage instrumentation of the libraries "
                        "links only with a sanitizer runtime")
  endif()
endif()

include(GNUInstallDirs)
include(cmake/Warnings.cmake)

find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
find_package(PNG REQUIRED)
if(SHADEPIPE_WITH_OSMESA)
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
endif()
# Through pkg-config: Debian's OpenImageIOConfig.cmake names /usr/include/opencv4, which
# exists only with libopencv-dev installed.
if(SHADEPIPE_WITH_OIIO)
  pkg_check_modules(OpenImageIO IMPORTED_TARGET OpenImageIO)
endif()

add_subdirectory(json)
add_subdirectory(render)
add_subdirectory(server)

if(SHADEPIPE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SHADEPIPE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SHADEPIPE_FUZZ)
  add_subdirectory(fuzz)
endif()

include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/shadepipeConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/shadepipeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadepipe)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/shadepipeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/shadepipeConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/shadepipeConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadepipe COMPONENT dev)
install(EXPORT shadepipeTargets NAMESPACE shadepipe::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadepipe COMPONENT dev)

include(cmake/Packaging.cmake)
