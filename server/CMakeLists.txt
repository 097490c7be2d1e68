# The shadepipe executable, in layers whose includes point down:
#   protocol/  the wire: framing, request parsing (request.cpp and its parts in request/),
#              replies (no GL, no processes)
#   service/   rendering a request, workers, the supervisor, transports, the common options
#   commands/  the command line: render, info, serve, compare (and main)
#   grading/   grade: assignments, the child service, reports
# It reaches the renderer only through shadepipe::render's public headers, and reads JSON
# with its own copy of shadepipe_json (json/).
file(GLOB_RECURSE server_sources CONFIGURE_DEPENDS protocol/*.cpp service/*.cpp commands/*.cpp
                                                   grading/*.cpp)
list(FILTER server_sources EXCLUDE REGEX "/main\\.cpp$")

# zlib deflates the palette PNGs that results files carry inline (grading/small_png.cpp).
find_package(ZLIB REQUIRED)

# Shared by the executable and the tests.
add_library(shadepipe_server_core STATIC ${server_sources})
target_include_directories(shadepipe_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# libseccomp: the render workers' system-call filter (service/sandbox.cpp).
pkg_check_modules(SECCOMP REQUIRED IMPORTED_TARGET libseccomp)
target_link_libraries(shadepipe_server_core
  PUBLIC shadepipe::render shadepipe_json nlohmann_json::nlohmann_json
  PRIVATE shadepipe_warnings shadepipe_sanitizers ZLIB::ZLIB PkgConfig::SECCOMP)

add_executable(shadepipe commands/main.cpp)
target_link_libraries(shadepipe PRIVATE shadepipe_server_core shadepipe_warnings shadepipe_sanitizers)
set_target_properties(shadepipe PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS shadepipe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT shadepipe)
