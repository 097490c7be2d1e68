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
