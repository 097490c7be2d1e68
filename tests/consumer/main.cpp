// Renders the default scene through the installed library and prints the centre pixel.
#include <shadepipe/context.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <cstdio>

int main() {
  auto context = shadepipe::Context::create();
  if (!context) {
    std::fprintf(stderr, "no context: %s\n", context.error().message.c_str());
    return 77;  // skipped
  }
  shadepipe::Renderer renderer(*context.value());
  shadepipe::Scene scene = shadepipe::default_scene();
  scene.width = scene.height = 64;
  auto out = renderer.render(scene);
  if (!out) {
    std::fprintf(stderr, "render failed: %s\n", out.error().message.c_str());
    return 1;
  }
  auto png = shadepipe::encode_png(out->image);
  const std::uint8_t* c = out->image.pixel(32, 32);
  std::printf("centre %d %d %d %d, png %zu bytes\n", c[0], c[1], c[2], c[3], png ? png->size() : 0);
  return png && c[0] > 0 && c[3] == 255 ? 0 : 1;
}
