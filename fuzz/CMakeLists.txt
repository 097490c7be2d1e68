# libFuzzer targets (-DSHADEPIPE_FUZZ=ON, clang, with -DSHADEPIPE_SANITIZE=ON so that they run
# under ASan + UBSan; the libraries carry -fsanitize=fuzzer-no-link, cmake/Warnings.cmake).
# fuzz/README.md says how to run them; scripts/fuzz.sh runs them all for a bounded time.
#
# CTest (label "fuzz"): fuzz_make_seeds writes the seed corpora into this build directory,
# then each target replays its seeds and every input under fuzz/regressions/<name>/ (the
# crashes found so far) once: a replay that crashes fails.
set(shadepipe_fuzzers framing request gltf png compare images)
set(shadepipe_fuzz_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)

add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                   ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(fuzz_make_seeds PRIVATE shadepipe_server_core shadepipe_warnings
                                              shadepipe_sanitizers)
add_test(NAME fuzz_make_seeds
  COMMAND fuzz_make_seeds ${shadepipe_fuzz_seeds} ${PROJECT_SOURCE_DIR})
# The seed generator runs without leak checking: it loads the OpenImageIO module to write the
# EXR/TIFF/JPEG seeds, and LeakSanitizer's tracer then dies at exit with SIGSEGV among the
# module's 261 libraries (no leak is reported; the tracer itself fails). The replays below and
# the fuzzers, which decode through the same module, keep leak checking on.
set_tests_properties(fuzz_make_seeds PROPERTIES LABELS "fuzz" FIXTURES_SETUP fuzz_seeds
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

foreach(name IN LISTS shadepipe_fuzzers)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                  ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(fuzz_${name} PRIVATE shadepipe_server_core shadepipe_warnings
                                             shadepipe_sanitizers)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)

  # Directories only (libFuzzer takes a mix of files and directories as corpus directories);
  # the seeds come first, so that nothing is ever written into the source tree.
  set(regressions)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  add_test(NAME fuzz_replay_${name}
    COMMAND fuzz_${name} -runs=0 ${shadepipe_fuzz_seeds}/${name} ${regressions})
  set_tests_properties(fuzz_replay_${name} PROPERTIES
    LABELS "fuzz" FIXTURES_REQUIRED fuzz_seeds TIMEOUT 300)
endforeach()
