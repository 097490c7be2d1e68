# Reliability tests (issue 8): the short soak (bench/soak.py), SIGKILL and SIGSTOP of workers
# at random phases, awkward clients (byte-by-byte and odd-chunk writers, slow readers,
# clients gone before reading), EGL failing (the OSMesa fallback), a full disk under the
# shader caches, and determinism of the PNG bytes. pytest, sharing tests/protocol/wire.py.
# The long runs (100,000 soak requests, 1,000 fault rounds) are documented in SECURITY.md.
set(shadepipe_reliability_pytest /usr/bin/python3 -m pytest -q -p no:cacheprovider)
foreach(name soak signals clients egl_failure full_disk determinism)
  add_test(NAME reliability_${name}
    COMMAND ${shadepipe_reliability_pytest} ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(reliability_${name} PROPERTIES
    LABELS "fault;reliability"
    TIMEOUT 900
    ENVIRONMENT "SHADEPIPE_BIN=$<TARGET_FILE:shadepipe>")
endforeach()
# Its bound is a time (every reply within 2 s of a fault, with --timeout-ms 1000): it runs
# alone, so that a fresh worker's first render is not slowed down by another test's.
set_tests_properties(reliability_signals PROPERTIES RUN_SERIAL TRUE)
