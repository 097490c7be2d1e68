# Run as `cmake -DOUT=file.cpp -DSOURCES="a.glsl|b.glsl" -P EmbedShaders.cmake`: writes a C++
# file holding each shader as a raw string literal, keyed by its file name. SOURCES is
# separated by "|" because a ";" would split the custom command's argument.
string(REPLACE "|" ";" SOURCES "${SOURCES}")
set(body "// Generated from shaders/ at build time. Do not edit.\n")
string(APPEND body "#include \"program/shader_sources.hpp\"\n\nnamespace shadepipe::detail {\n")
string(APPEND body "const std::vector<EmbeddedShader>& embedded_shaders() {\n")
string(APPEND body "  static const std::vector<EmbeddedShader> shaders = {\n")
foreach(src IN LISTS SOURCES)
  get_filename_component(name "${src}" NAME)
  file(READ "${src}" text)
  string(APPEND body "    {\"${name}\", R\"glsl_src(${text})glsl_src\"},\n")
endforeach()
string(APPEND body "  };\n  return shaders;\n}\n}  // namespace shadepipe::detail\n")
file(WRITE "${OUT}.tmp" "${body}")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
