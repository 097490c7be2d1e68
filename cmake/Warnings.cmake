# Project-wide warning and sanitizer flags, carried by interface targets so that only our own
# targets get them (never the consumers of the installed package).
add_library(shadepipe_warnings INTERFACE)
target_compile_options(shadepipe_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wimplicit-fallthrough -Wformat=2
  $<$<BOOL:${SHADEPIPE_WERROR}>:-Werror>)

add_library(shadepipe_sanitizers INTERFACE)
if(SHADEPIPE_SANITIZE)
  target_compile_options(shadepipe_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(shadepipe_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
install(TARGETS shadepipe_warnings shadepipe_sanitizers EXPORT shadepipeTargets)
