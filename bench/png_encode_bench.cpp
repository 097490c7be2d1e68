// The PNG encoder table of BENCHMARKS.md: shadepipe's writer at its fast level (its own filter
// and deflate) and at libdeflate's levels, against libpng over zlib at levels 1 and 6 (what a
// minimal program writes, as the floor does), on real renders read from PNG files. One
// core: the parallel mode of levels 1 to 3 is off except in the row that names it.
//
//   shadepipe_png_bench [--reps N] [--slow] IMAGE.png...
// (--slow adds libdeflate's level 12, about a second per S1 encode)
// prints, per image, a Markdown table: median ms per encode, MB/s of RGBA input, bytes, and
// bytes against zlib level 6, from interleaved rounds over every row; then the default again,
// its encodes back to back (its buffers in cache, as in a worker that does nothing else).
// Every output is decoded again and compared with the input.
#include <png.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include <shadepipe/png.hpp>

namespace {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;

/// libpng writing to memory at a zlib level and filter set, the image as RGB when opaque.
Bytes libpng_encode(const shadepipe::Image& image, int level, int filters) {
  Bytes out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return {};
  }
  png_set_write_fn(
      png, &out,
      [](png_structp p, png_bytep data, png_size_t n) {
        auto* o = static_cast<Bytes*>(png_get_io_ptr(p));
        o->insert(o->end(), data, data + n);
      },
      nullptr);
  png_set_compression_level(png, level);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, filters);
  const auto w = static_cast<std::size_t>(image.width);
  bool opaque = true;
  for (std::size_t i = 3; i < image.rgba.size(); i += 4) opaque = opaque && image.rgba[i] == 255;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8,
               opaque ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (opaque) png_set_filler(png, 0, PNG_FILLER_AFTER);  // drops the fourth byte
  for (int y = 0; y < image.height; ++y)
    png_write_row(png, image.rgba.data() + static_cast<std::size_t>(y) * w * 4);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

struct Row {
  std::string name;
  std::function<Bytes()> encode;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 50;
  bool slow = false;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--reps" && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--slow")
      slow = true;
    else
      files.push_back(a);
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: shadepipe_png_bench [--reps N] [--slow] IMAGE.png...\n");
    return 2;
  }
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    const Bytes bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto decoded = shadepipe::decode_png(bytes);
    if (!decoded) {
      std::fprintf(stderr, "%s: %s\n", file.c_str(), decoded.error().message.c_str());
      return 1;
    }
    const shadepipe::Image image = std::move(*decoded);
    shadepipe::PngEncoder encoder;
    auto ours = [&](int level, bool parallel,
                    shadepipe::PngFilter filter = shadepipe::PngFilter::up) {
      return [&encoder, &image, level, parallel, filter] {
        shadepipe::PngOptions o;
        o.compression = level;
        o.parallel = parallel;
        o.filter = filter;
        return *encoder.encode(image, o);
      };
    };
    using shadepipe::PngFilter;
    std::vector<Row> rows = {
        {"shadepipe fast, its own filter per row (the default)",
         ours(shadepipe::kPngFast, false, PngFilter::adaptive)},
        {"shadepipe fast, Up filter", ours(shadepipe::kPngFast, false)},
        {"shadepipe level 0 (stored)", ours(0, false)},
        {"shadepipe level 1 (libdeflate-1), Up filter", ours(1, false)},
        {"shadepipe level 1, 2 threads (the default before issue 17)", ours(1, true)},
        {"shadepipe level 1, adaptive filter", ours(1, false, PngFilter::adaptive)},
        {"shadepipe level 2 (libdeflate-2)", ours(2, false)},
        {"shadepipe level 3 (libdeflate-3)", ours(3, false)},
        {"shadepipe level 6 (libdeflate-6)", ours(6, false)},
        {"shadepipe level 9 (libdeflate-9)", ours(9, false)},
        {"libpng + zlib-1, Up filter", [&] { return libpng_encode(image, 1, PNG_FILTER_UP); }},
        {"libpng + zlib-6, adaptive filters (the floor)",
         [&] { return libpng_encode(image, 6, PNG_ALL_FILTERS); }},
    };
    if (slow) rows.insert(rows.end() - 2, {"shadepipe level 12 (libdeflate-12)", ours(12, false)});
    const double mb = static_cast<double>(image.rgba.size()) / 1e6;
    std::printf("\n%s: %d x %d, %.2f MB of RGBA\n\n", file.c_str(), image.width, image.height, mb);
    std::printf(
        "| encoder | ms | MB/s | bytes | / zlib-6 |\n| --- | ---: | ---: | ---: | ---: |\n");
    std::vector<double> ms(rows.size());
    std::vector<std::size_t> size(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const Bytes out = rows[r].encode();  // warm: buffers, compressor, helper thread
      auto back = shadepipe::decode_png(out);
      if (!back || back->rgba != image.rgba) {
        std::fprintf(stderr, "%s: %s does not decode to the image\n", file.c_str(),
                     rows[r].name.c_str());
        return 1;
      }
      size[r] = out.size();
    }
    // Rounds over all rows, so that whatever else loads the machine falls on all alike.
    std::vector<std::vector<double>> times(rows.size());
    for (int k = 0; k < reps; ++k)
      for (std::size_t r = 0; r < rows.size(); ++r) {
        const auto a = Clock::now();
        const Bytes out = rows[r].encode();
        times[r].push_back(std::chrono::duration<double, std::milli>(Clock::now() - a).count());
      }
    // The default once more, its encodes back to back: what a worker that only encodes
    // sees (a GPU host's), where the rounds above leave every row's buffers out of cache.
    std::vector<double> back_to_back;
    for (int k = 0; k < reps; ++k) {
      const auto a = Clock::now();
      const Bytes out = rows.front().encode();
      back_to_back.push_back(std::chrono::duration<double, std::milli>(Clock::now() - a).count());
    }
    const double zlib6 = static_cast<double>(size.back());
    auto print_row = [&](const std::string& name, double t, std::size_t written) {
      std::printf("| %s | %.3f | %.0f | %zu | %.2fx |\n", name.c_str(), t, mb / t * 1e3, written,
                  static_cast<double>(written) / zlib6);
    };
    for (std::size_t r = 0; r < rows.size(); ++r)
      print_row(rows[r].name, median(times[r]), size[r]);
    print_row(rows.front().name + ", back to back", median(back_to_back), size.front());
  }
  return 0;
}
