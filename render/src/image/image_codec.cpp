// The OpenImageIO module's loader and the library's side of image_codec.hpp. The module is
// looked for in a folder shadepipe/ in three places, first found wins: beside the binary
// this code is in (libshadepipe_render.so, installed or in the build tree), in the install
// libdir, and in the build tree's render/ folder (for test executables that link the render
// objects). It is
// opened RTLD_NODELETE: OpenImageIO keeps threads and static state that must not be
// unmapped under them, and a process that needed it once is likely to again.
#include <shadepipe/image_codec.hpp>
#include <shadepipe/png.hpp>

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <string>

#include "image/codec_module.hpp"

namespace shadepipe {

namespace {

constexpr const char* kModuleFile = "libshadepipe_oiio.so";

#ifdef SHADEPIPE_HAVE_OIIO
std::string folder_of_this_binary() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&image_codec_built), &info) == 0 ||
      info.dli_fname == nullptr)
    return {};
  std::string path = info.dli_fname;
  const auto slash = path.rfind('/');
  return (slash == std::string::npos ? std::string(".") : path.substr(0, slash)) + "/shadepipe";
}
#endif

/// A PNG through the library's own decoder (decode_png), not OpenImageIO's PNG reader: that
/// one leaks on some corrupt files (libpng's longjmp skips its destructors), and the service
/// reads PNG this way everywhere else. The IHDR's size is checked against `limits` first.
Result<DecodedImage> decode_png_file(std::span<const std::uint8_t> bytes,
                                     const DecodeLimits& limits) {
  constexpr std::size_t kIhdrEnd = 8 + 8 + 13;  // signature, chunk length and type, IHDR data
  if (bytes.size() < kIhdrEnd ||
      std::string_view(reinterpret_cast<const char*>(&bytes[12]), 4) != std::string_view("IHDR"))
    return make_error(ErrorCode::image_decode, "png: the file does not start with an IHDR chunk");
  const auto be32 = [&](std::size_t at) {
    return std::uint32_t(bytes[at]) << 24 | std::uint32_t(bytes[at + 1]) << 16 |
           std::uint32_t(bytes[at + 2]) << 8 | std::uint32_t(bytes[at + 3]);
  };
  const std::uint64_t width = be32(16), height = be32(20);
  const int depth = bytes[24], colour_type = bytes[25];
  const std::uint64_t pixels = width * height;
  if (pixels > limits.max_pixels)
    return make_error(ErrorCode::limit_exceeded,
                      "png: the image declares " + std::to_string(width) + "x" +
                          std::to_string(height) + " pixels, over the limit of " +
                          std::to_string(limits.max_pixels));
  if (pixels > limits.max_bytes / (4 * sizeof(float)))  // divided: no wrap-around
    return make_error(ErrorCode::limit_exceeded, "png: decoding the image takes " +
                                                     std::to_string(pixels * 4 * sizeof(float)) +
                                                     " bytes, over the limit of " +
                                                     std::to_string(limits.max_bytes));
  auto image = decode_png(bytes);
  if (!image) return image.error();
  DecodedImage out;
  out.width = image->width;
  out.height = image->height;
  out.format = ImageFormat::png;
  // Colour types 0 grey, 2 RGB, 3 palette, 4 grey + alpha, 6 RGBA.
  out.channels = colour_type == 0 ? 1 : colour_type == 4 ? 2 : colour_type == 6 ? 4 : 3;
  out.bits = depth;
  out.rgba.resize(image->rgba.size());
  std::transform(image->rgba.begin(), image->rgba.end(), out.rgba.begin(),
                 [](std::uint8_t v) { return static_cast<float>(v) / 255.0f; });
  return out;
}

Error unsupported(ImageFormat format, const std::string& why) {
  return make_error(ErrorCode::unsupported_format,
                    std::string(to_string(format)) + " needs OpenImageIO, which " + why);
}

}  // namespace

std::string_view to_string(ImageFormat format) {
  switch (format) {
    case ImageFormat::png:
      return "png";
    case ImageFormat::exr:
      return "exr";
    case ImageFormat::tiff:
      return "tiff";
    case ImageFormat::jpeg:
      return "jpeg";
  }
  return "png";
}

std::string_view mime_type(ImageFormat format) {
  switch (format) {
    case ImageFormat::png:
      return "image/png";
    case ImageFormat::exr:
      return "image/x-exr";
    case ImageFormat::tiff:
      return "image/tiff";
    case ImageFormat::jpeg:
      return "image/jpeg";
  }
  return "image/png";
}

std::optional<ImageFormat> sniff_image_format(std::span<const std::uint8_t> b) {
  const auto starts = [&](std::initializer_list<std::uint8_t> magic) {
    return b.size() >= magic.size() && std::equal(magic.begin(), magic.end(), b.begin());
  };
  if (starts({0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a})) return ImageFormat::png;
  if (starts({0x76, 0x2f, 0x31, 0x01})) return ImageFormat::exr;
  if (starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42})) return ImageFormat::tiff;
  if (starts({0xff, 0xd8, 0xff})) return ImageFormat::jpeg;
  return std::nullopt;
}

bool image_codec_built() {
#ifdef SHADEPIPE_HAVE_OIIO
  return true;
#else
  return false;
#endif
}

std::string image_codec_directory() {
#ifdef SHADEPIPE_HAVE_OIIO
  for (const std::string& dir : {folder_of_this_binary(), std::string(SHADEPIPE_OIIO_INSTALL_DIR),
                                 std::string(SHADEPIPE_OIIO_BUILD_DIR)})
    if (!dir.empty() && ::access((dir + "/" + kModuleFile).c_str(), R_OK) == 0) return dir;
#endif
  return {};
}

struct ImageCodec::Module {
  const detail::CodecModule* codec = nullptr;
};

ImageCodec::ImageCodec(std::shared_ptr<Module> module) : module_(std::move(module)) {}
ImageCodec::~ImageCodec() = default;

Result<std::shared_ptr<const ImageCodec>> ImageCodec::load(ImageFormat format) {
  if (!image_codec_built())
    return unsupported(format, "this build leaves out (SHADEPIPE_WITH_OIIO=OFF)");
  const std::string dir = image_codec_directory();
  if (dir.empty())
    return unsupported(format, std::string("cannot be loaded: ") + kModuleFile +
                                   " is not installed next to libshadepipe_render");
  const std::string path = dir + "/" + kModuleFile;
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
  if (handle == nullptr) {
    const char* e = ::dlerror();
    return unsupported(format, "cannot be loaded: " + std::string(e != nullptr ? e : path));
  }
  using Entry = detail::CodecModule* (*)();
  auto entry = reinterpret_cast<Entry>(::dlsym(handle, detail::kCodecEntryPoint));
  const detail::CodecModule* codec = entry != nullptr ? entry() : nullptr;
  if (codec == nullptr || codec->abi() != detail::kCodecAbi)
    return unsupported(format, "cannot be loaded: " + path + " is of another shadepipe version");
  auto module = std::make_shared<Module>();
  module->codec = codec;
  return std::shared_ptr<const ImageCodec>(new ImageCodec(std::move(module)));
}

std::string ImageCodec::version() const {
  return module_->codec->version();
}

Result<std::vector<std::uint8_t>> ImageCodec::encode(const FloatImage& color, ImageFormat format,
                                                     bool exr_float,
                                                     const std::vector<float>* depth) const {
  if (format != ImageFormat::exr && format != ImageFormat::tiff)
    return make_error(ErrorCode::image_encode,
                      "the codec writes exr and tiff, not " + std::string(to_string(format)));
  const std::size_t n =
      std::size_t(std::max(color.width, 0)) * std::size_t(std::max(color.height, 0));
  if (color.width < 1 || color.height < 1 || color.rgba.size() != n * 4)
    return make_error(ErrorCode::image_encode, "a malformed float image cannot be encoded");
  const bool z = depth != nullptr;
  if (z && (format != ImageFormat::exr || depth->size() != n))
    return make_error(ErrorCode::image_encode, "depth is written to exr only, one value a pixel");
  const std::size_t channels = z ? 5 : 4;
  std::vector<float> values(n * channels);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 4; ++c)
      values[i * channels + c] = static_cast<float>(color.rgba[i * 4 + c]);
    if (z) values[i * channels + 4] = (*depth)[i];
  }
  detail::CodecPixels pixels;
  pixels.width = color.width;
  pixels.height = color.height;
  pixels.channel_names = {"R", "G", "B", "A"};
  if (z) pixels.channel_names.emplace_back("Z");
  pixels.values = values.data();
  detail::CodecEncodeOptions options;
  options.format = std::string(to_string(format));
  options.half = !exr_float;
  std::vector<std::uint8_t> out;
  if (auto o = module_->codec->encode(pixels, options, out); !o.ok())
    return make_error(ErrorCode::image_encode, o.message);
  return out;
}

Result<DecodedImage> ImageCodec::decode(std::span<const std::uint8_t> bytes,
                                        const DecodeLimits& limits) const {
  if (bytes.size() > limits.max_file_bytes)
    return make_error(ErrorCode::limit_exceeded,
                      "the image file has " + std::to_string(bytes.size()) +
                          " bytes, over the limit of " + std::to_string(limits.max_file_bytes));
  const auto format = sniff_image_format(bytes);
  if (!format)
    return make_error(ErrorCode::image_decode,
                      "not a PNG, EXR, TIFF or JPEG file (unknown signature)");
  if (*format == ImageFormat::png) return decode_png_file(bytes, limits);
  detail::CodecImage image;
  if (auto o = module_->codec->decode(bytes, limits.max_pixels, limits.max_bytes, image); !o.ok())
    return make_error(o.failure == detail::CodecFailure::limit ? ErrorCode::limit_exceeded
                                                               : ErrorCode::image_decode,
                      std::string(to_string(*format)) + ": " + o.message);
  DecodedImage out;
  out.width = image.header.width;
  out.height = image.header.height;
  out.format = *format;
  out.channels = image.header.channels;
  out.bits = image.header.bits;
  out.is_float = image.header.is_float;
  out.rgba = std::move(image.rgba);
  return out;
}

}  // namespace shadepipe
