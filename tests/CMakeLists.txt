# Test tiers, visible as CTest labels: unit (no GL), gl (needs a context; skips cleanly
# without one), golden, protocol, stability, fault.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB unit_sources CONFIGURE_DEPENDS unit/*_test.cpp)
add_executable(shadepipe_unit_tests ${unit_sources})
target_include_directories(shadepipe_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/render/src
                                                        ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(shadepipe_unit_tests PRIVATE shadepipe_render_obj shadepipe_server_core
  GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers)
target_compile_definitions(shadepipe_unit_tests PRIVATE
  SHADEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(shadepipe_unit_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)

file(GLOB gl_sources CONFIGURE_DEPENDS gl/*_test.cpp)
if(gl_sources)
  add_executable(shadepipe_gl_tests ${gl_sources})
  target_include_directories(shadepipe_gl_tests PRIVATE ${PROJECT_SOURCE_DIR}/render/src
                                                        ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(shadepipe_gl_tests PRIVATE shadepipe_render_obj shadepipe_server_core
    GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers)
  target_compile_definitions(shadepipe_gl_tests PRIVATE
    SHADEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SHADEPIPE_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
    SHADEPIPE_BIN="$<TARGET_FILE:shadepipe>")
  add_dependencies(shadepipe_gl_tests shadepipe)
  gtest_discover_tests(shadepipe_gl_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS gl)
endif()

# Golden images: examples/ rendered and compared with tests/golden/*.png.
add_executable(shadepipe_golden_tests golden/golden_test.cpp)
target_include_directories(shadepipe_golden_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(shadepipe_golden_tests PRIVATE shadepipe_render_obj shadepipe_server_core
  GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers)
target_compile_definitions(shadepipe_golden_tests PRIVATE
  SHADEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SHADEPIPE_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
gtest_discover_tests(shadepipe_golden_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "gl;golden")

# Packaging: an outside project finds the installed shadepipe and links shadepipe::render.
add_test(NAME package_find_package_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer)
set_tests_properties(package_find_package_consumer PROPERTIES LABELS "package" SKIP_RETURN_CODE 77)

# The request JSON Schema against the examples and the canonical scenes (python3-jsonschema).
add_test(NAME schema_requests
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/schema)
set_tests_properties(schema_requests PROPERTIES LABELS "unit")
