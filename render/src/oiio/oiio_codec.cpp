// libshadepipe_oiio.so: EXR and TIFF writing and EXR/TIFF/JPEG reading through
// OpenImageIO, entirely in memory (IOVecOutput / IOMemReader handed over as the
// "oiio:ioproxy"), behind the plain interface of image/codec_module.hpp. It is a module of
// its own because OpenImageIO maps some 260 shared libraries: only the processes and the
// requests that need one of these formats load it (image_codec.cpp).
//
// Reading is for untrusted bytes (a student's or an instructor's reference): the format is
// chosen from the file's signature among the three allowed (no other OpenImageIO plugin is
// ever reached), the header is read and checked against the caller's limits before a pixel
// is decoded, volumes and absurd channel counts are refused, and alpha stays unassociated
// ("oiio:UnassociatedAlpha"), as the PNG decoder and the renderer keep it. OpenImageIO's own
// thread pools are set to one thread: a render worker has its own cores to mind.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

#include "image/codec_module.hpp"

namespace shadepipe::detail {

namespace {

namespace oiio = OIIO;

/// The most channels a file may declare (RGBA, Z and a few others are what images carry).
constexpr int kMaxChannels = 64;

/// The data window a header-only read accepts (2^28 pixels, 16384 squared: more than any
/// limit a caller sets, few enough that OpenEXR's offset table stays within reason).
constexpr std::uint64_t kHeaderOnlyPixels = std::uint64_t{1} << 28;

/// The file name whose extension tells OpenImageIO which reader to use, from the signature;
/// empty for anything else.
std::string reader_name(std::span<const std::uint8_t> b) {
  const auto starts = [&](std::initializer_list<std::uint8_t> magic) {
    return b.size() >= magic.size() && std::equal(magic.begin(), magic.end(), b.begin());
  };
  if (starts({0x76, 0x2f, 0x31, 0x01})) return "in.exr";
  if (starts({'I', 'I', 42, 0}) || starts({'M', 'M', 0, 42})) return "in.tif";
  if (starts({0xff, 0xd8, 0xff})) return "in.jpg";
  return {};
}

CodecOutcome failed(CodecFailure f, std::string message) {
  return CodecOutcome{f, std::move(message)};
}

/// What scan_exr_header found: the first part's data window in pixels (0 when absent).
struct ExrExtent {
  std::uint64_t pixels = 0;
};

std::uint32_t le32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

/// `s` quoted when it is printable ASCII (it goes into a JSON reply), else a placeholder.
std::string printable(const std::string& s) {
  const bool ok = std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
  return ok ? "\"" + s + "\"" : std::string("(a name that is not printable ASCII)");
}

/// Walks an EXR file's header(s) before OpenEXR sees them. OpenEXR allocates each attribute's
/// declared size before reading it, and the offset table from the data window, so a file of
/// a few hundred bytes could make it allocate gigabytes. An attribute larger than what is
/// left of the file, a name without its terminator, an inverted data window or a header that
/// runs past the end is refused here; the data window's pixel count comes back so that the
/// caller's limit is checked before the offset table is read.
CodecOutcome scan_exr_header(std::span<const std::uint8_t> b, ExrExtent& extent) {
  constexpr std::uint32_t kMultipart = 0x1000;
  constexpr std::size_t kMaxName = 256;  // 255 characters with long names, and the NUL
  constexpr int kMaxParts = 1024;
  if (b.size() < 8) return failed(CodecFailure::decode, "the file ends inside its EXR header");
  const bool multipart = (le32(b.data() + 4) & kMultipart) != 0;
  std::size_t at = 8;
  const auto truncated = [] {
    return failed(CodecFailure::decode, "the file ends inside its EXR header");
  };
  const auto read_string = [&](std::string& s) {
    const std::size_t end = std::min(b.size(), at + kMaxName);
    for (std::size_t i = at; i < end; ++i)
      if (b[i] == 0) {
        s.assign(reinterpret_cast<const char*>(b.data() + at), i - at);
        at = i + 1;
        return true;
      }
    return false;
  };
  for (int part = 0; part < kMaxParts; ++part) {
    if (at >= b.size()) return truncated();
    if (part > 0 && b[at] == 0) return {};  // the empty header that ends a multipart list
    for (;;) {
      if (at >= b.size()) return truncated();
      if (b[at] == 0) {
        ++at;
        break;
      }
      std::string name, type;
      if (!read_string(name) || !read_string(type) || b.size() - at < 4)
        return failed(CodecFailure::decode,
                      "an EXR attribute's name or type is unterminated or runs past the end");
      const std::uint32_t size = le32(b.data() + at);
      at += 4;
      if (size > b.size() - at)
        return failed(CodecFailure::decode, "EXR attribute " + printable(name) + " declares " +
                                                std::to_string(size) + " bytes, but only " +
                                                std::to_string(b.size() - at) +
                                                " are left in the file");
      if (part == 0 && name == "dataWindow" && type == "box2i" && size == 16) {
        const auto v = [&](int i) {
          return static_cast<std::int64_t>(static_cast<std::int32_t>(le32(b.data() + at + 4 * i)));
        };
        const std::int64_t w = v(2) - v(0) + 1, h = v(3) - v(1) + 1;
        if (w < 1 || h < 1)
          return failed(CodecFailure::decode, "the EXR data window is empty or inverted");
        extent.pixels = static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h);
      }
      at += size;
    }
    if (!multipart) return {};
  }
  return failed(CodecFailure::decode,
                "more than " + std::to_string(kMaxParts) + " parts in one EXR file");
}

/// OpenImageIO's pending global error text, if any (consumed).
std::string global_error() {
  std::string e = oiio::geterror();
  return e.empty() ? "no reason given" : e;
}

class OiioCodec final : public CodecModule {
 public:
  OiioCodec() {
    oiio::attribute("threads", 1);
    oiio::attribute("exr_threads", 1);
  }

  int abi() const override { return kCodecAbi; }
  std::string version() const override { return OIIO_VERSION_STRING; }

  CodecOutcome encode(const CodecPixels& pixels, const CodecEncodeOptions& options,
                      std::vector<std::uint8_t>& out) const override {
    const bool exr = options.format == "exr";
    if (!exr && options.format != "tiff")
      return failed(CodecFailure::encode, "the module writes exr and tiff, not " + options.format);
    const int channels = static_cast<int>(pixels.channel_names.size());
    if (pixels.width < 1 || pixels.height < 1 || channels < 1 || pixels.values == nullptr)
      return failed(CodecFailure::encode, "an empty image cannot be written");
    out.clear();
    oiio::Filesystem::IOVecOutput proxy(out);
    const std::string name = exr ? "out.exr" : "out.tif";
    auto writer = oiio::ImageOutput::create(name, &proxy);
    if (!writer)
      return failed(CodecFailure::encode, "no " + options.format + " writer: " + global_error());
    const oiio::TypeDesc colour =
        exr ? (options.half ? oiio::TypeDesc::HALF : oiio::TypeDesc::FLOAT)
            : oiio::TypeDesc::UINT16;
    oiio::ImageSpec spec(pixels.width, pixels.height, channels, colour);
    spec.channelnames = pixels.channel_names;
    spec.alpha_channel = channels >= 4 ? 3 : -1;
    spec.z_channel = -1;
    for (int c = 0; c < channels; ++c)
      if (pixels.channel_names[static_cast<std::size_t>(c)] == "Z") spec.z_channel = c;
    if (spec.z_channel >= 0) {
      // Depth keeps float whatever the colour's precision: half has 11 bits.
      spec.channelformats.assign(static_cast<std::size_t>(channels), colour);
      spec.channelformats[static_cast<std::size_t>(spec.z_channel)] = oiio::TypeDesc::FLOAT;
    }
    spec.attribute("compression", "zip");
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (exr) spec.attribute("oiio:ColorSpace", "Linear");
    spec.attribute("Software", "shadepipe");
    if (!writer->open(name, spec))
      return failed(CodecFailure::encode, options.format + ": " + writer->geterror());
    if (!writer->write_image(oiio::TypeDesc::FLOAT, pixels.values) || !writer->close())
      return failed(CodecFailure::encode, options.format + ": " + writer->geterror());
    return {};
  }

  CodecOutcome header(std::span<const std::uint8_t> bytes, CodecHeader& out) const override {
    std::unique_ptr<oiio::ImageInput> reader;
    oiio::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    return open(bytes, proxy, reader, out);
  }

  CodecOutcome decode(std::span<const std::uint8_t> bytes, std::uint64_t max_pixels,
                      std::uint64_t max_bytes, CodecImage& out) const override {
    std::unique_ptr<oiio::ImageInput> reader;
    oiio::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    if (auto o = open(bytes, proxy, reader, out.header, max_pixels); !o.ok()) return o;
    const CodecHeader& h = out.header;
    const std::uint64_t pixels = std::uint64_t(h.width) * std::uint64_t(h.height);
    if (pixels > max_pixels)
      return failed(CodecFailure::limit, "the image declares " + std::to_string(h.width) + "x" +
                                             std::to_string(h.height) +
                                             " pixels, over the limit of " +
                                             std::to_string(max_pixels));
    const std::uint64_t decoded = pixels * std::uint64_t(h.channels) * sizeof(float);
    const std::uint64_t kept = pixels * 4 * sizeof(float);
    if (decoded > max_bytes || kept > max_bytes)
      return failed(CodecFailure::limit,
                    "decoding the image takes " + std::to_string(std::max(decoded, kept)) +
                        " bytes, over the limit of " + std::to_string(max_bytes));
    std::vector<float> all(static_cast<std::size_t>(pixels) * static_cast<std::size_t>(h.channels));
    if (!reader->read_image(0, 0, 0, h.channels, oiio::TypeDesc::FLOAT, all.data()))
      return failed(CodecFailure::decode, h.format + ": " + reader->geterror());
    const oiio::ImageSpec& spec = reader->spec();
    const int n = h.channels;
    const int alpha = spec.alpha_channel >= 0 && spec.alpha_channel < n ? spec.alpha_channel
                      : n == 2                                          ? 1
                      : n >= 4                                          ? 3
                                                                        : -1;
    out.rgba.resize(static_cast<std::size_t>(pixels) * 4);
    for (std::size_t i = 0; i < pixels; ++i) {
      const float* p = &all[i * static_cast<std::size_t>(n)];
      float* q = &out.rgba[i * 4];
      const bool grey = n < 3;
      q[0] = p[0];
      q[1] = grey ? p[0] : p[1];
      q[2] = grey ? p[0] : p[2];
      q[3] = alpha >= 0 ? p[alpha] : 1.0f;
    }
    return {};
  }

 private:
  /// Opens the reader over `proxy` and fills the header; refuses what the callers must
  /// never see (an unknown signature, volumes, a huge channel count, an empty image).
  /// An EXR's header is walked first (scan_exr_header); a data window over `max_pixels` is
  /// refused before OpenEXR reads the offset table it sizes.
  static CodecOutcome open(std::span<const std::uint8_t> bytes,
                           oiio::Filesystem::IOMemReader& proxy,
                           std::unique_ptr<oiio::ImageInput>& reader, CodecHeader& out,
                           std::uint64_t max_pixels = kHeaderOnlyPixels) {
    const std::string name = reader_name(bytes);
    if (name.empty())
      return failed(
          CodecFailure::decode,
          "not an EXR, TIFF or JPEG file (unknown signature; PNG is read by the library itself)");
    if (name == "in.exr") {
      ExrExtent extent;
      if (auto o = scan_exr_header(bytes, extent); !o.ok()) return o;
      if (extent.pixels > max_pixels)
        return failed(CodecFailure::limit,
                      "the image's data window holds " + std::to_string(extent.pixels) +
                          " pixels, over the limit of " + std::to_string(max_pixels));
    }
    oiio::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    oiio::Filesystem::IOProxy* p = &proxy;
    config.attribute("oiio:ioproxy", oiio::TypeDesc::PTR, &p);
    reader = oiio::ImageInput::create(name, false, &config, &proxy);
    if (!reader) return failed(CodecFailure::decode, "no reader: " + global_error());
    oiio::ImageSpec spec;
    if (!reader->open(name, spec, config)) {
      std::string e = reader->geterror();
      return failed(CodecFailure::decode, e.empty() ? global_error() : e);
    }
    out.format = reader->format_name();
    out.width = spec.width;
    out.height = spec.height;
    out.channels = spec.nchannels;
    out.bits = static_cast<int>(spec.format.size() * 8);
    out.is_float = spec.format.basetype == oiio::TypeDesc::HALF ||
                   spec.format.basetype == oiio::TypeDesc::FLOAT ||
                   spec.format.basetype == oiio::TypeDesc::DOUBLE;
    if (spec.width < 1 || spec.height < 1 || spec.depth != 1)
      return failed(CodecFailure::decode,
                    "the image is empty or a volume (" + std::to_string(spec.width) + "x" +
                        std::to_string(spec.height) + "x" + std::to_string(spec.depth) + ")");
    if (spec.nchannels < 1 || spec.nchannels > kMaxChannels)
      return failed(CodecFailure::decode, "the image declares " + std::to_string(spec.nchannels) +
                                              " channels (1 to " + std::to_string(kMaxChannels) +
                                              " are read)");
    return {};
  }
};

}  // namespace

}  // namespace shadepipe::detail

extern "C" __attribute__((visibility("default"))) shadepipe::detail::CodecModule*
shadepipe_oiio_codec_v1() {
  static shadepipe::detail::OiioCodec codec;
  return &codec;
}
