# The shadepipe executable: CLI, transports, framing, request parsing, worker supervision.
# It reaches the renderer only through shadepipe::render's public headers.
file(GLOB server_sources CONFIGURE_DEPENDS *.cpp)
list(FILTER server_sources EXCLUDE REGEX "/main\\.cpp$")

# Shared by the executable and the tests.
add_library(shadepipe_server_core STATIC ${server_sources})
target_include_directories(shadepipe_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(shadepipe_server_core
  PUBLIC shadepipe::render nlohmann_json::nlohmann_json
  PRIVATE shadepipe_warnings shadepipe_sanitizers)

add_executable(shadepipe main.cpp)
target_link_libraries(shadepipe PRIVATE shadepipe_server_core shadepipe_warnings shadepipe_sanitizers)
set_target_properties(shadepipe PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS shadepipe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
