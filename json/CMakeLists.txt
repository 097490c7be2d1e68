# shadepipe_json — reading untrusted JSON: the guarded text parser (parse_json_text), JSON
# pointers, and the field readers with their one failure type (shadepipe/json/reader.hpp).
# Both the render library (its glTF checks) and the server (requests, grading assignments)
# read JSON this way, so it sits below both.
#
# Static and position-independent: it is linked PRIVATE into libshadepipe_render.so and again
# into the server. Its symbols are hidden (here, and by a pragma in the reader's headers for
# what they define inline), so the shared library does not export them and each of the two
# keeps its own copy. json_text.hpp has no such pragma: the server embeds JsonLimits in its
# own option structs, which GCC refuses for a hidden type, and it defines nothing inline.
# It uses Error, Result and make_error from <shadepipe/error.hpp>, which are header-only: it
# links nothing of render.
file(GLOB json_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(shadepipe_json STATIC ${json_sources})
target_include_directories(shadepipe_json PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/render/include>)
target_link_libraries(shadepipe_json
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE shadepipe_warnings shadepipe_sanitizers)
set_target_properties(shadepipe_json PROPERTIES
  POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
