# Test tiers, visible as CTest labels: unit (no GL), gl (needs a context; skips cleanly
# without one), golden, protocol, stability, fault, reliability. Folders: json/ (the JSON
# reader library), render/ and server/ (unit and gl tests of each), golden/, stability/,
# protocol/, grading/, reliability/, schema/, consumer/.
find_package(GTest REQUIRED)
include(GoogleTest)

# Test code itself is compiled at -O1 in the optimised configurations: the code under test
# (the libraries) keeps the build type's flags, and half of a clean build's compile time is
# the tests' own translation units (gtest and nlohmann::json expansions), which gain nothing
# from -O2. Every test binary links this.
add_library(shadepipe_test_code INTERFACE)
target_compile_options(shadepipe_test_code INTERFACE
  $<$<CONFIG:RelWithDebInfo,Release,MinSizeRel>:-O1>)

# Test binaries follow the code they test, and each links the render code once:
#  - render tests link the library's object files (shadepipe_render_obj), so its internal
#    headers under render/src are reachable, and nothing of the server;
#  - server tests link the server core, which reaches the renderer as every user does,
#    through shadepipe::render and its public headers.
function(shadepipe_test_target name labels)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST TEST_LIST ${name}_TESTS)
  # The labels are set once the tests are discovered (at ctest time), by a file included
  # after the discovery's own: gtest_discover_tests' PROPERTIES would split "gl;golden" and
  # take "golden" for a property name.
  set(label_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${label_file}
       "foreach(t IN LISTS ${name}_TESTS)\n"
       "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\")\n"
       "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${label_file})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    SHADEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHADEPIPE_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
    SHADEPIPE_BIN="$<TARGET_FILE:shadepipe>")
  add_dependencies(${name} shadepipe)
endfunction()

# shadepipe_add_render_gtest(NAME LABELS SOURCES...)
function(shadepipe_add_render_gtest name labels)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/render/src)
  target_link_libraries(${name} PRIVATE shadepipe_render_obj
    GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers
    shadepipe_test_code)
  shadepipe_test_target(${name} "${labels}")
endfunction()

# shadepipe_add_server_gtest(NAME LABELS SOURCES...)
function(shadepipe_add_server_gtest name labels)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE shadepipe_server_core
    GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers
    shadepipe_test_code)
  shadepipe_test_target(${name} "${labels}")
endfunction()

# The JSON reader library on its own (json/): nothing of render or the server.
file(GLOB json_unit_sources CONFIGURE_DEPENDS json/*_test.cpp)
add_executable(shadepipe_json_unit_tests ${json_unit_sources})
target_link_libraries(shadepipe_json_unit_tests PRIVATE shadepipe_json
  GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers
    shadepipe_test_code)
gtest_discover_tests(shadepipe_json_unit_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)

file(GLOB render_unit_sources CONFIGURE_DEPENDS render/unit/*_test.cpp)
shadepipe_add_render_gtest(shadepipe_render_unit_tests unit ${render_unit_sources})
file(GLOB render_gl_sources CONFIGURE_DEPENDS render/gl/*_test.cpp)
shadepipe_add_render_gtest(shadepipe_render_gl_tests gl ${render_gl_sources})

file(GLOB server_unit_sources CONFIGURE_DEPENDS server/unit/*_test.cpp)
shadepipe_add_server_gtest(shadepipe_server_unit_tests unit ${server_unit_sources})
file(GLOB server_gl_sources CONFIGURE_DEPENDS server/gl/*_test.cpp)
shadepipe_add_server_gtest(shadepipe_server_gl_tests gl ${server_gl_sources})

# Golden images: examples/ parsed as the service parses them, rendered and compared with
# tests/golden/*.png.
shadepipe_add_server_gtest(shadepipe_golden_tests "gl;golden" golden/golden_test.cpp)
# The PNG bytes of examples/ and bench/scenes/ against bench/results/image-hashes.txt.
add_test(NAME golden_image_bytes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/golden/image_bytes.sh $<TARGET_FILE:shadepipe>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(golden_image_bytes PROPERTIES LABELS "gl;golden" SKIP_RETURN_CODE 77)

# Packaging: an outside project finds the installed shadepipe and links shadepipe::render.
add_test(NAME package_find_package_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set_tests_properties(package_find_package_consumer PROPERTIES LABELS "package" SKIP_RETURN_CODE 77)
# The Debian packages (cmake/Packaging.cmake): built by CPack, lintian-clean of errors, and
# run from an unpacked root.
add_test(NAME package_debian
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/deb.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/package_debian)
set_tests_properties(package_debian PROPERTIES LABELS "package" SKIP_RETURN_CODE 77 TIMEOUT 300)

# The request JSON Schema against the examples and the canonical scenes (python3-jsonschema).
add_test(NAME schema_requests
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/schema)
set_tests_properties(schema_requests PROPERTIES LABELS "unit")
add_subdirectory(stability)
add_subdirectory(protocol)
add_subdirectory(grading)
add_subdirectory(reliability)
add_subdirectory(scaleout)
add_subdirectory(accuracy)
