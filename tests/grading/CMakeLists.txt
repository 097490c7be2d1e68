# Grading tests: `shadepipe grade` on the worked example (examples/grading) through a child
# `shadepipe serve`, and the bounds on student shaders at the protocol level (an endless
# loop, a shader that takes minutes to link, oversized sources), each answered in time with
# the next request served; and one compare reply for both paths (serve and --in-process
# write the same results, whose reply parts follow api/schema/reply.schema.json). pytest,
# like tests/protocol (whose wire.py they share). test_report: the junit and html formats,
# the report in headless Chromium (skipped without it; scripts/install-deps.sh installs it).
set(shadepipe_grading_pytest /usr/bin/python3 -m pytest -q -p no:cacheprovider)
foreach(name grading bounds compare_reply report)
  add_test(NAME grading_${name}
    COMMAND ${shadepipe_grading_pytest} ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(grading_${name} PROPERTIES
    LABELS "protocol;grading"
    TIMEOUT 600
    ENVIRONMENT "SHADEPIPE_BIN=$<TARGET_FILE:shadepipe>")
endforeach()
