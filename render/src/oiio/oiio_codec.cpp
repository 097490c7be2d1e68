// libshadepipe_oiio.so: EXR and TIFF writing and EXR/TIFF/JPEG reading through
// OpenImageIO, entirely in memory (IOVecOutput / a bounded IOMemReader handed over as the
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
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>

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

/// OpenImageIO 2.4's IOMemReader with its reads bounds-checked. Its own pread trusts the
/// offset: a negative one (an EXR's line offset table comes from the file) passes its size
/// check by unsigned wrap-around and copies from before the buffer (a fuzzer's find). Reads
/// outside the buffer return nothing, which the format readers report as a short file.
class BoundedMemReader final : public oiio::Filesystem::IOMemReader {
 public:
  using IOMemReader::IOMemReader;

  std::size_t read(void* buf, std::size_t size) override {
    const std::size_t n = pread(buf, size, m_pos);
    m_pos += static_cast<std::int64_t>(n);
    return n;
  }

  std::size_t pread(void* buf, std::size_t size, std::int64_t offset) override {
    const std::size_t total = m_buf.size();
    if (offset < 0 || static_cast<std::uint64_t>(offset) >= total || size == 0) return 0;
    const std::size_t n = std::min(size, total - static_cast<std::size_t>(offset));
    std::memcpy(buf, m_buf.data() + offset, n);
    return n;
  }
};

/// `s` quoted when it is printable ASCII (it goes into a JSON reply), else a placeholder.
std::string printable(const std::string& s) {
  const bool ok = std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
  return ok ? "\"" + s + "\"" : std::string("(a name that is not printable ASCII)");
}

/// Why OpenEXR 3.1 would read an attribute value of `type` other than as exactly the
/// `value` bytes its header declares, or allocate more than them; empty when it reads it
/// by its size. Most known types have a fixed size that OpenEXR reads whatever the header
/// says (a mismatch puts the rest of the header out of step, and a misread size further on
/// can then be anything); a channel list, a string vector and a preview image are read by
/// their content; an ID manifest is refused (it sizes its own decompression). Unknown types
/// are kept as opaque bytes of the declared size.
std::string exr_value_problem(const std::string& type, std::span<const std::uint8_t> value) {
  static constexpr std::pair<std::string_view, std::size_t> kFixed[] = {{"box2i", 16},
                                                                        {"box2f", 16},
                                                                        {"chromaticities", 32},
                                                                        {"compression", 1},
                                                                        {"deepImageState", 1},
                                                                        {"double", 8},
                                                                        {"envmap", 1},
                                                                        {"float", 4},
                                                                        {"int", 4},
                                                                        {"keycode", 28},
                                                                        {"lineOrder", 1},
                                                                        {"m33f", 36},
                                                                        {"m33d", 72},
                                                                        {"m44f", 64},
                                                                        {"m44d", 128},
                                                                        {"rational", 8},
                                                                        {"tiledesc", 9},
                                                                        {"timecode", 8},
                                                                        {"v2i", 8},
                                                                        {"v2f", 8},
                                                                        {"v2d", 16},
                                                                        {"v3i", 12},
                                                                        {"v3f", 12},
                                                                        {"v3d", 24}};
  const std::size_t n = value.size();
  for (const auto& [name, bytes] : kFixed)
    if (type == name)
      return n == bytes ? std::string()
                        : "is " + std::to_string(n) + " bytes, but a " + type + " is " +
                              std::to_string(bytes);
  if (type == "chlist") {
    std::size_t at = 0;
    for (;;) {
      const auto end = std::find(value.begin() + static_cast<std::ptrdiff_t>(at), value.end(), 0);
      if (end == value.end()) return "has a channel name that runs past its end";
      const std::size_t length = static_cast<std::size_t>(end - value.begin()) - at;
      at += length + 1;
      if (length == 0) break;
      if (n - at < 16) return "ends inside a channel's description";
      at += 16;
    }
    return at == n ? std::string() : "holds " + std::to_string(n - at) + " bytes past its list";
  }
  if (type == "stringvector") {
    for (std::size_t at = 0; at < n;) {
      if (n - at < 4) return "ends inside a string's length";
      const std::uint32_t length = le32(value.data() + at);
      at += 4;
      if (length > n - at) return "holds a string longer than itself";
      at += length;
    }
    return {};
  }
  if (type == "preview") {
    if (n < 8) return "is shorter than a preview's size";
    const std::uint64_t pixels = std::uint64_t{le32(value.data())} * le32(value.data() + 4);
    // Compared by division first: 4 * pixels can wrap around 2^64.
    return pixels <= (n - 8) / 4 && 8 + 4 * pixels == n ? std::string()
                                                        : "does not hold the preview it declares";
  }
  if (type == "idmanifest") return "is an ID manifest, which shadepipe does not read";
  return {};
}

/// Walks an EXR file's header(s) before OpenEXR sees them. OpenEXR allocates each attribute's
/// declared size before reading it, and the offset table from the data window, so a file of
/// a few hundred bytes could make it allocate gigabytes. An attribute larger than what is
/// left of the file or one OpenEXR would read other than by its size (exr_value_problem), a
/// name without its terminator, an inverted data window or a header that runs past the end
/// is refused here; the data window's pixel count comes back so that the caller's limit is
/// checked before the offset table is read.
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
      if (const std::string why = exr_value_problem(type, b.subspan(at, size)); !why.empty())
        return failed(CodecFailure::decode, "EXR attribute " + printable(name) + " " + why);
      if (part == 0 && name == "dataWindow" && type == "box2i") {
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
    BoundedMemReader proxy(bytes.data(), bytes.size());
    return open(bytes, proxy, reader, out);
  }

  CodecOutcome decode(std::span<const std::uint8_t> bytes, std::uint64_t max_pixels,
                      std::uint64_t max_bytes, CodecImage& out) const override {
    std::unique_ptr<oiio::ImageInput> reader;
    BoundedMemReader proxy(bytes.data(), bytes.size());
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
  static CodecOutcome open(std::span<const std::uint8_t> bytes, BoundedMemReader& proxy,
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
