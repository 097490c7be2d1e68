# Grading tests: `shadepipe grade` on the worked example (examples/grading) through a child
# `shadepipe serve`, and the bounds on student shaders at the protocol level (an endless
# loop, a shader that takes minutes to link, oversized sources), each answered in time with
# the next request served; and one compare reply for both paths (serve and --in-process
# write the same results, whose reply parts follow api/schema/reply.schema.json); and the
# Gradescope and PrairieLearn bundles of examples/grading in their platforms' folder layouts
# (platforms); how grade is run: one submission or a folder, the formats' usage errors
# (grade_modes); the junit and html formats, the report in headless Chromium (report;
# skipped without it; scripts/install-deps.sh installs it). pytest, like tests/protocol
# (whose wire.py they share).
set(shadepipe_grading_pytest /usr/bin/python3 -m pytest -q -p no:cacheprovider)
# platforms and report are labelled grading only, so that the sanitizer build's protocol
# tier (scripts/test.sh) leaves them out: they run the platform bundles' scripts and a
# browser on the same writers that grade_modes already drives through every format there,
# and would cost CI a minute and a half under ASan.
foreach(name grading bounds compare_reply grade_modes platforms report)
  if(name STREQUAL "platforms" OR name STREQUAL "report")
    set(grading_labels "grading")
  else()
    set(grading_labels "protocol;grading")
  endif()
  add_test(NAME grading_${name}
    COMMAND ${shadepipe_grading_pytest} ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(grading_${name} PROPERTIES
    LABELS "${grading_labels}"
    TIMEOUT 600
    ENVIRONMENT "SHADEPIPE_BIN=$<TARGET_FILE:shadepipe>")
endforeach()
