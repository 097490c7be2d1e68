# Benchmarks (not tests): see BENCHMARKS.md.

# The speed/accuracy trade-off study (bench/run_tradeoff.sh runs it and plots the result).
# It links the server core for the request parser, so that --scene reads the same JSON as
# the service does.
add_executable(shadepipe_tradeoff tradeoff.cpp)
target_link_libraries(shadepipe_tradeoff PRIVATE shadepipe::render shadepipe_server_core
                                                 shadepipe_warnings shadepipe_sanitizers)

# The floor: a minimal EGL + GL program rendering S1/S2 (see floor_egl.cpp), the measuring
# stick of bench/run_bench.sh. It calls GL directly on purpose, outside the library.
add_executable(shadepipe_floor floor_egl.cpp)
target_link_libraries(shadepipe_floor PRIVATE PkgConfig::EGL PNG::PNG shadepipe_warnings)

# The PNG encoder table (BENCHMARKS.md): shadepipe's encode levels against libpng + zlib on
# real renders (png_encode_bench.cpp).
add_executable(shadepipe_png_bench png_encode_bench.cpp)
target_link_libraries(shadepipe_png_bench PRIVATE shadepipe::render PNG::PNG shadepipe_warnings)

# The accuracy budget's validation study (BENCHMARKS.md, "Issue 21"; bench/run_accuracy.sh
# runs it and plots the result).
add_executable(shadepipe_accuracy_study accuracy_study.cpp)
target_link_libraries(shadepipe_accuracy_study PRIVATE shadepipe::render shadepipe_warnings
                                                       shadepipe_sanitizers)
