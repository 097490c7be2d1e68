// Small PNGs for reports that carry their images inline (PrairieLearn's results.json must
// stay under 1 MB with every scene's three images in it; Gradescope's HTML output): an
// image is box-filtered down to a largest side, reduced to a palette of at most 256
// colours and written as an 8-bit indexed PNG (colour type 3): exact for an image of at
// most 256 colours; beyond that a median cut picks 256, enough for the smooth ramps of a
// few hues that renders and diff heatmaps are.
// Every step is integer arithmetic on the pixels alone: the same image gives the same
// bytes on every run.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>

namespace shadepipe::server {

/// An image as palette indices: `palette` holds RGBA entries (4 bytes each, at most 256),
/// `index` one entry number per pixel, top row first.
struct IndexedImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> palette;  ///< RGBA quadruples
  std::vector<std::uint8_t> index;    ///< width * height entries

  std::size_t colours() const { return palette.size() / 4; }
};

/// `image` scaled so that neither side exceeds `max_side` (aspect kept, each side at least
/// 1): every output pixel is the rounded mean of the source pixels whose centres fall in
/// its box. An image already small enough is returned unchanged.
Image box_downscale(const Image& image, int max_side);

/// The palette image of `image`: exact (palette sorted by RGBA value) when it has at most
/// 256 distinct colours, otherwise 256 colours chosen by median cut (each the mean of its
/// box, weighted by pixel count) and every pixel mapped to its box's colour.
IndexedImage palette_reduce(const Image& image);

/// An 8-bit indexed PNG (IHDR colour type 3, PLTE, tRNS when an entry is not opaque, IDAT
/// deflated by zlib at level 9, rows unfiltered). Fails with image_encode on a malformed
/// image (a side below 1, an index past the palette, an empty or oversized palette).
Result<std::string> encode_indexed_png(const IndexedImage& image);

/// Decodes `png`, downscales it to `max_side`, palette-reduces and encodes it. Fails with
/// image_decode when `png` is not a PNG.
Result<std::string> small_png(std::string_view png, int max_side);

/// "data:image/png;base64,..." for `png`.
std::string png_data_url(std::string_view png);

}  // namespace shadepipe::server
