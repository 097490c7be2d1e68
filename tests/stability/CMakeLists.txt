# Stability tier: the GL renderer at numerical extremes against the float64 reference
# (docs/MODEL.md#extremes, api/NUMERICS.md). Needs a GL context; skips cleanly without one unless
# SHADEPIPE_REQUIRE_GL=1.
file(GLOB stability_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(shadepipe_stability_tests ${stability_sources})
target_include_directories(shadepipe_stability_tests PRIVATE ${PROJECT_SOURCE_DIR}/render/src
                                                             ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(shadepipe_stability_tests PRIVATE shadepipe_render_obj
  GTest::gtest GTest::gtest_main shadepipe_warnings shadepipe_sanitizers
  shadepipe_test_code)
target_compile_definitions(shadepipe_stability_tests PRIVATE
  SHADEPIPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SHADEPIPE_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
gtest_discover_tests(shadepipe_stability_tests DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS "stability")
# Once more on one backend with the lighting compiled into the shaders as constants
# (InlineLighting::always): the extremes must hold on that path too, or keep uniforms.
gtest_discover_tests(shadepipe_stability_tests DISCOVERY_MODE PRE_TEST
  TEST_PREFIX "inlined/" TEST_FILTER "*egl_device*"
  PROPERTIES LABELS "stability" ENVIRONMENT "SHADEPIPE_TEST_INLINE_LIGHTING=always")
