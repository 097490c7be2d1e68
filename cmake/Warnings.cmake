# Project-wide warning and sanitizer flags, carried by interface targets so that only our own
# targets get them (never the consumers of the installed package).
add_library(shadepipe_warnings INTERFACE)
target_compile_options(shadepipe_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wimplicit-fallthrough -Wformat=2
  $<$<BOOL:${SHADEPIPE_WERROR}>:-Werror>
  # GCC 12 at -O3 (Release) reports -Wrestrict on std::string concatenation inside libstdc++
  # (GCC bug 105651, a false positive), so that check is off for GCC before 13.
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

add_library(shadepipe_sanitizers INTERFACE)
if(SHADEPIPE_SANITIZE)
  target_compile_options(shadepipe_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(shadepipe_sanitizers INTERFACE -fsanitize=address,undefined)
  if(SHADEPIPE_FUZZ)
    # libFuzzer's coverage feedback for every object of ours; fuzz/ links the fuzzer itself.
    target_compile_options(shadepipe_sanitizers INTERFACE -fsanitize=fuzzer-no-link)
  endif()
endif()
install(TARGETS shadepipe_warnings shadepipe_sanitizers EXPORT shadepipeTargets)
