#include "grading/small_png.hpp"

#include <algorithm>
#include <array>
#include <span>
#include <utility>

#include <zlib.h>

#include <shadepipe/png.hpp>

#include "protocol/reply.hpp"

namespace shadepipe::server {

namespace {

constexpr std::size_t kMaxPalette = 256;

std::uint32_t pack(const std::uint8_t* p) {
  return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 |
         std::uint32_t{p[3]};
}

std::uint8_t channel(std::uint32_t colour, int c) {
  return static_cast<std::uint8_t>(colour >> (24 - 8 * c));
}

/// A distinct colour and how many pixels have it.
struct ColourCount {
  std::uint32_t colour;
  std::size_t count;
};

/// The distinct colours of `image`, sorted by packed RGBA value.
std::vector<ColourCount> histogram(const Image& image) {
  std::vector<std::uint32_t> colours;
  colours.reserve(image.rgba.size() / 4);
  for (std::size_t i = 0; i + 3 < image.rgba.size(); i += 4)
    colours.push_back(pack(&image.rgba[i]));
  std::sort(colours.begin(), colours.end());
  std::vector<ColourCount> out;
  for (std::uint32_t c : colours) {
    if (out.empty() || out.back().colour != c)
      out.push_back({c, 1});
    else
      ++out.back().count;
  }
  return out;
}

/// A run [begin, end) of histogram entries that becomes one palette entry, with its widest
/// channel and that channel's range.
struct Box {
  std::size_t begin, end;
  int widest = 0, range = 0;
};

/// `box` with its widest channel found.
Box measured(const std::vector<ColourCount>& entries, Box box) {
  box.range = -1;
  for (int c = 0; c < 4; ++c) {
    int lo = 255, hi = 0;
    for (std::size_t i = box.begin; i < box.end; ++i) {
      const int v = channel(entries[i].colour, c);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (hi - lo > box.range) {
      box.widest = c;
      box.range = hi - lo;
    }
  }
  return box;
}

/// Median cut: splits the box with the widest channel range at its pixel-count median along
/// that channel until there are kMaxPalette boxes.
std::vector<Box> median_cut(std::vector<ColourCount>& entries) {
  std::vector<Box> boxes{measured(entries, {0, entries.size()})};
  while (boxes.size() < kMaxPalette) {
    std::size_t pick = boxes.size();
    int pick_range = 0;
    for (std::size_t b = 0; b < boxes.size(); ++b)
      if (boxes[b].range > pick_range) {
        pick = b;
        pick_range = boxes[b].range;
      }
    if (pick == boxes.size()) break;  // every box is one colour
    const Box box = boxes[pick];
    const int c = box.widest;
    const auto first = entries.begin() + static_cast<std::ptrdiff_t>(box.begin);
    const auto last = entries.begin() + static_cast<std::ptrdiff_t>(box.end);
    std::sort(first, last, [c](const ColourCount& a, const ColourCount& b) {
      const auto ka = channel(a.colour, c), kb = channel(b.colour, c);
      return ka != kb ? ka < kb : a.colour < b.colour;
    });
    std::size_t total = 0;
    for (std::size_t i = box.begin; i < box.end; ++i) total += entries[i].count;
    std::size_t split = box.begin + 1, seen = entries[box.begin].count;
    while (split + 1 < box.end && 2 * seen < total) seen += entries[split++].count;
    boxes[pick] = measured(entries, {box.begin, split});
    boxes.push_back(measured(entries, {split, box.end}));
  }
  return boxes;
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>(v >> shift));
}

void put_chunk(std::string& out, const char (&type)[5], const std::string& data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.append(type, 4);
  out += data;
  const auto* bytes = reinterpret_cast<const Bytef*>(out.data() + start);
  put_u32(out, static_cast<std::uint32_t>(
                   crc32(crc32(0L, Z_NULL, 0), bytes, static_cast<uInt>(out.size() - start))));
}

}  // namespace

Image box_downscale(const Image& image, int max_side) {
  const int longest = std::max(image.width, image.height);
  if (max_side < 1 || longest <= max_side) return image;
  const auto scaled = [&](int side) {
    return std::max(
        1, static_cast<int>((static_cast<long long>(side) * max_side + longest / 2) / longest));
  };
  Image out{scaled(image.width), scaled(image.height), {}};
  out.rgba.resize(static_cast<std::size_t>(out.width) * out.height * 4);
  for (int y = 0; y < out.height; ++y) {
    const int y0 = y * image.height / out.height, y1 = (y + 1) * image.height / out.height;
    for (int x = 0; x < out.width; ++x) {
      const int x0 = x * image.width / out.width, x1 = (x + 1) * image.width / out.width;
      // Colours weighted by alpha, so that transparent pixels lend the box no colour.
      std::array<std::uint64_t, 3> weighted{}, plain{};
      std::uint64_t alpha = 0, n = 0;
      for (int sy = y0; sy < y1; ++sy)
        for (int sx = x0; sx < x1; ++sx) {
          const std::uint8_t* p = image.pixel(sx, sy);
          for (int c = 0; c < 3; ++c) {
            weighted[c] += std::uint64_t{p[c]} * p[3];
            plain[c] += p[c];
          }
          alpha += p[3];
          ++n;
        }
      std::uint8_t* q = out.pixel(x, y);
      for (int c = 0; c < 3; ++c)
        q[c] = static_cast<std::uint8_t>(alpha > 0 ? (weighted[c] + alpha / 2) / alpha
                                                   : (plain[c] + n / 2) / n);
      q[3] = static_cast<std::uint8_t>((alpha + n / 2) / n);
    }
  }
  return out;
}

IndexedImage palette_reduce(const Image& image) {
  std::vector<ColourCount> entries = histogram(image);
  std::vector<Box> boxes;
  if (entries.size() <= kMaxPalette) {
    for (std::size_t i = 0; i < entries.size(); ++i) boxes.push_back({i, i + 1});
  } else {
    boxes = median_cut(entries);
  }
  IndexedImage out{image.width, image.height, {}, {}};
  // lookup: every distinct colour with its palette entry, sorted by colour.
  std::vector<std::pair<std::uint32_t, std::uint8_t>> lookup;
  lookup.reserve(entries.size());
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    std::array<std::uint64_t, 4> sum{};
    std::uint64_t n = 0;
    for (std::size_t i = boxes[b].begin; i < boxes[b].end; ++i) {
      for (int c = 0; c < 4; ++c)
        sum[c] += std::uint64_t{channel(entries[i].colour, c)} * entries[i].count;
      n += entries[i].count;
      lookup.emplace_back(entries[i].colour, static_cast<std::uint8_t>(b));
    }
    for (int c = 0; c < 4; ++c)
      out.palette.push_back(static_cast<std::uint8_t>((sum[c] + n / 2) / n));
  }
  std::sort(lookup.begin(), lookup.end());
  out.index.reserve(image.rgba.size() / 4);
  for (std::size_t i = 0; i + 3 < image.rgba.size(); i += 4) {
    const std::uint32_t c = pack(&image.rgba[i]);
    const auto at = std::lower_bound(lookup.begin(), lookup.end(), std::pair{c, std::uint8_t{0}});
    out.index.push_back(at->second);
  }
  return out;
}

Result<std::string> encode_indexed_png(const IndexedImage& image) {
  const std::size_t colours = image.colours();
  if (image.width < 1 || image.height < 1 ||
      image.index.size() != static_cast<std::size_t>(image.width) * image.height || colours < 1 ||
      colours > kMaxPalette || image.palette.size() % 4 != 0)
    return make_error(ErrorCode::image_encode, "malformed palette image");
  for (std::uint8_t i : image.index)
    if (i >= colours)
      return make_error(ErrorCode::image_encode, "a pixel indexes past the palette");

  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32(ihdr, static_cast<std::uint32_t>(image.width));
  put_u32(ihdr, static_cast<std::uint32_t>(image.height));
  ihdr +=
      std::string("\x08\x03\x00\x00\x00", 5);  // 8 bits, palette, deflate, no filter, no interlace
  put_chunk(out, "IHDR", ihdr);

  std::string plte, trns;
  std::size_t last_translucent = 0;
  for (std::size_t e = 0; e < colours; ++e) {
    plte.append(reinterpret_cast<const char*>(&image.palette[e * 4]), 3);
    trns.push_back(static_cast<char>(image.palette[e * 4 + 3]));
    if (image.palette[e * 4 + 3] != 255) last_translucent = e + 1;
  }
  put_chunk(out, "PLTE", plte);
  if (last_translucent > 0) put_chunk(out, "tRNS", trns.substr(0, last_translucent));

  const std::size_t row = static_cast<std::size_t>(image.width);
  std::string raw;
  raw.reserve((row + 1) * image.height);
  for (int y = 0; y < image.height; ++y) {
    raw.push_back('\0');  // filter type none: the best for palette indices
    raw.append(reinterpret_cast<const char*>(&image.index[y * row]), row);
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string idat(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(idat.data()), &size,
                reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()),
                9) != Z_OK)
    return make_error(ErrorCode::image_encode, "zlib could not compress the palette image");
  idat.resize(size);
  put_chunk(out, "IDAT", idat);
  put_chunk(out, "IEND", {});
  return out;
}

Result<std::string> small_png(std::string_view png, int max_side) {
  auto decoded =
      decode_png(std::span(reinterpret_cast<const std::uint8_t*>(png.data()), png.size()));
  if (!decoded) return decoded.error();
  return encode_indexed_png(palette_reduce(box_downscale(decoded.value(), max_side)));
}

std::string png_data_url(std::string_view png) {
  return "data:image/png;base64," + base64_encode(png);
}

}  // namespace shadepipe::server
