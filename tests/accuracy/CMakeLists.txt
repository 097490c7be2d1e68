# The accuracy tier (label "accuracy"): the accuracy budget held on a fixed set of the
# validation study's random scenes (bench/accuracy_scenes.hpp), measured against the float64
# reference. It needs a GL context (skips without one) and takes several seconds, so it is
# not in the "gl" label the sanitizer build runs.
shadepipe_add_render_gtest(shadepipe_accuracy_tests accuracy accuracy_budget_test.cpp)
target_include_directories(shadepipe_accuracy_tests PRIVATE ${PROJECT_SOURCE_DIR}/bench)
