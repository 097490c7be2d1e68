# Test tiers, visible as CTest labels: unit (no GL), gl (needs a context; skips cleanly
# without one), golden, protocol, stability, fault, reliability.
find_package(GTest REQUIRED)
include(GoogleTest)

# shadepipe_add_gtest(NAME LABELS SOURCES...): a GoogleTest binary over the library's object
# files (so internal headers under render/src are reachable) and the server core, each test
# its own CTest entry with the given labels.
function(shadepipe_add_gtest name labels)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/render/src
                                             ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE shadepipe_render_obj shadepipe_server_core
    GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers)
  target_compile_definitions(${name} PRIVATE
    SHADEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHADEPIPE_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
    SHADEPIPE_BIN="$<TARGET_FILE:shadepipe>")
  add_dependencies(${name} shadepipe)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "${labels}")
endfunction()

file(GLOB unit_sources CONFIGURE_DEPENDS unit/*_test.cpp)
shadepipe_add_gtest(shadepipe_unit_tests unit ${unit_sources})

file(GLOB gl_sources CONFIGURE_DEPENDS gl/*_test.cpp)
shadepipe_add_gtest(shadepipe_gl_tests gl ${gl_sources})

# Golden images: examples/ rendered and compared with tests/golden/*.png.
shadepipe_add_gtest(shadepipe_golden_tests "gl;golden" golden/golden_test.cpp)

# Packaging: an outside project finds the installed shadepipe and links shadepipe::render.
add_test(NAME package_find_package_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set_tests_properties(package_find_package_consumer PROPERTIES LABELS "package" SKIP_RETURN_CODE 77)

# The request JSON Schema against the examples and the canonical scenes (python3-jsonschema).
add_test(NAME schema_requests
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/schema)
set_tests_properties(schema_requests PROPERTIES LABELS "unit")
add_subdirectory(stability)
add_subdirectory(protocol)
add_subdirectory(grading)
add_subdirectory(reliability)
