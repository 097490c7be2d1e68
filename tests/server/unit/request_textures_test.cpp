// The request fields of real assets (api/REQUEST.md): "textures" (PNG blobs and files
// beneath the asset root, their wrap and filter options, names, limits), materials'
// "texture" and "texture_transform", inline meshes' "topology", "colors" and "texcoords",
// "exposure" and "camera": {"fit"}. Each rule with the exact code, pointer and, where a
// client reads it, message. The PNGs are made here with encode_png.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include <shadepipe/json/json_text.hpp>
#include <shadepipe/png.hpp>

#include "protocol/request.hpp"
#include "server/unit/request_parsing.hpp"

namespace shadepipe::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::Bytes;

using testing::parse;
using testing::parse_fail;
using testing::parse_ok;

/// A width x height image whose pixel (x, y) is (x, y, 7, 255 - x).
Image gradient(int width, int height) {
  Image image{width, height, std::vector<std::uint8_t>(std::size_t(width) * height * 4)};
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* p = image.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(x);
      p[1] = static_cast<std::uint8_t>(y);
      p[2] = 7;
      p[3] = static_cast<std::uint8_t>(255 - x);
    }
  }
  return image;
}

/// A width x height image of one grey: its PNG is far smaller than its pixels.
Image flat(int width, int height) {
  return Image{width, height, std::vector<std::uint8_t>(std::size_t(width) * height * 4, 128)};
}

Bytes png_of(const Image& image) {
  auto png = encode_png(image);
  EXPECT_TRUE(png.ok());
  return png.ok() ? png.value() : Bytes{};
}

/// One texture "uTex" from blob 0, with `options` merged in.
json blob_texture(json options = json::object()) {
  options["blob"] = 0;
  return {{"textures", {{"uTex", options}}}};
}

/// A temporary asset root (with a file beside it, outside), removed at the end of the test.
struct AssetDir {
  fs::path top =
      fs::temp_directory_path() / ("shadepipe-textures-" + std::to_string(::getpid()) + "-" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::path root = top / "root";
  AssetDir() {
    fs::create_directories(root / "img");
    std::ofstream(top / "outside.png") << "outside";
  }
  ~AssetDir() { fs::remove_all(top); }
  AssetDir(const AssetDir&) = delete;
  AssetDir& operator=(const AssetDir&) = delete;
  void write(const std::string& relative, const Bytes& bytes) const {
    std::ofstream(root / relative, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
  }
  ParseContext context() const {
    ParseContext c;
    c.asset_root = root.string();
    return c;
  }
};

// ---- textures ------------------------------------------------------------------------

TEST(RequestTextures, BlobDecodesWithTheDefaults) {
  const Image image = gradient(5, 3);
  const Request r = parse_ok(blob_texture(), {png_of(image)});
  ASSERT_EQ(r.scene.textures.size(), 1u);
  const Texture& t = r.scene.textures.at("uTex");
  ASSERT_NE(t.image, nullptr);
  EXPECT_EQ(t.image->width, 5);
  EXPECT_EQ(t.image->height, 3);
  EXPECT_EQ(t.image->rgba, image.rgba);
  EXPECT_EQ(t.wrap_s, TextureWrap::repeat);
  EXPECT_EQ(t.wrap_t, TextureWrap::repeat);
  EXPECT_EQ(t.mag_filter, TextureFilter::linear);
  EXPECT_EQ(t.min_filter, TextureFilter::linear);
  EXPECT_TRUE(t.mipmaps);
  EXPECT_TRUE(r.warnings.empty());
  // No "textures": none.
  EXPECT_TRUE(parse_ok(json::object()).scene.textures.empty());
}

TEST(RequestTextures, WrapAndFilterOptions) {
  const std::vector<Bytes> blobs{png_of(gradient(2, 2))};
  Request r = parse_ok(
      blob_texture({{"wrap", "clamp_to_edge"}, {"filter", "nearest"}, {"mipmaps", false}}), blobs);
  const Texture* t = &r.scene.textures.at("uTex");
  EXPECT_EQ(t->wrap_s, TextureWrap::clamp_to_edge);
  EXPECT_EQ(t->wrap_t, TextureWrap::clamp_to_edge);
  EXPECT_EQ(t->mag_filter, TextureFilter::nearest);
  EXPECT_EQ(t->min_filter, TextureFilter::nearest);
  EXPECT_FALSE(t->mipmaps);
  // Per axis, and per filter: the specific fields override "wrap" and "filter".
  r = parse_ok(blob_texture({{"wrap", "mirrored_repeat"},
                             {"wrap_t", "clamp_to_edge"},
                             {"filter", "nearest"},
                             {"min_filter", "linear"}}),
               blobs);
  t = &r.scene.textures.at("uTex");
  EXPECT_EQ(t->wrap_s, TextureWrap::mirrored_repeat);
  EXPECT_EQ(t->wrap_t, TextureWrap::clamp_to_edge);
  EXPECT_EQ(t->mag_filter, TextureFilter::nearest);
  EXPECT_EQ(t->min_filter, TextureFilter::linear);
  r = parse_ok(blob_texture({{"wrap_s", "clamp_to_edge"}, {"mag_filter", "nearest"}}), blobs);
  t = &r.scene.textures.at("uTex");
  EXPECT_EQ(t->wrap_s, TextureWrap::clamp_to_edge);
  EXPECT_EQ(t->wrap_t, TextureWrap::repeat);
  EXPECT_EQ(t->mag_filter, TextureFilter::nearest);
  EXPECT_EQ(t->min_filter, TextureFilter::linear);

  Error e = parse_fail(blob_texture({{"wrap", "clamp"}}), blobs);
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/textures/uTex/wrap");
  EXPECT_EQ(e.message,
            "unknown wrap mode \"clamp\" at /textures/uTex/wrap (expected \"repeat\", "
            "\"mirrored_repeat\" or \"clamp_to_edge\")");
  e = parse_fail(blob_texture({{"wrap_t", "clamp_to_egde"}}), blobs);
  EXPECT_EQ(e.path, "/textures/uTex/wrap_t");
  EXPECT_NE(e.message.find("did you mean \"clamp_to_edge\""), std::string::npos) << e.message;
  e = parse_fail(blob_texture({{"min_filter", "nearst"}}), blobs);
  EXPECT_EQ(e.path, "/textures/uTex/min_filter");
  EXPECT_NE(e.message.find("did you mean \"nearest\""), std::string::npos) << e.message;
  e = parse_fail(blob_texture({{"mipmaps", 1}}), blobs);
  EXPECT_EQ(e.path, "/textures/uTex/mipmaps");
  e = parse_fail(blob_texture({{"wrpa", "repeat"}}), blobs);
  EXPECT_EQ(e.path, "/textures/uTex/wrpa");
  EXPECT_NE(e.message.find("did you mean \"wrap\""), std::string::npos) << e.message;
}

TEST(RequestTextures, NamesAreGlslSamplerNames) {
  const std::vector<Bytes> blobs{png_of(gradient(1, 1))};
  const json one = {{"blob", 0}};
  const Request r = parse_ok(
      {{"textures", {{"uTex", one}, {"material.diffuse", one}, {"uTex2[1]", one}, {"_t", one}}}},
      blobs);
  EXPECT_EQ(r.scene.textures.size(), 4u);
  EXPECT_TRUE(r.scene.textures.contains("material.diffuse"));
  EXPECT_TRUE(r.scene.textures.contains("uTex2[1]"));
  for (const char* bad :
       {"brick-wall.png", "2tex", "u Tex", "uTex[]", "uTex[a]", "a..b", "gl_Tex"}) {
    const Error e = parse_fail({{"textures", {{bad, one}}}}, blobs);
    EXPECT_EQ(e.code, ErrorCode::invalid_request) << bad;
    EXPECT_EQ(e.path, pointer_append("/textures", bad)) << bad;
    EXPECT_NE(e.message.find("is not a GLSL sampler name"), std::string::npos) << e.message;
  }
  const Error e = parse_fail({{"textures", {{"a/b", one}}}}, blobs);
  EXPECT_EQ(e.path, "/textures/a~1b");
  EXPECT_EQ(parse_fail({{"textures", {{"", one}}}}, blobs).path, "/textures/");
  EXPECT_EQ(parse_fail({{"textures", json::array()}}).path, "/textures");
  EXPECT_EQ(parse_fail({{"textures", {{"uTex", 0}}}}).path, "/textures/uTex");
}

TEST(RequestTextures, BlobReferencesAreChecked) {
  const std::vector<Bytes> blobs{png_of(gradient(1, 1))};
  Error e = parse_fail({{"textures", {{"uTex", json::object()}}}}, blobs);
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/textures/uTex");
  EXPECT_EQ(e.message,
            "/textures/uTex needs \"blob\" (the index of a blob attached to the message) or "
            "\"file\" (a path beneath the server's asset root)");
  e = parse_fail({{"textures", {{"uTex", {{"blob", 0}, {"file", "a.png"}}}}}}, blobs);
  EXPECT_EQ(e.path, "/textures/uTex/file");
  EXPECT_EQ(e.message, "/textures/uTex has both \"blob\" and \"file\"; give one");
  e = parse_fail({{"textures", {{"uTex", {{"blob", 1}}}}}}, blobs);
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/textures/uTex/blob");
  EXPECT_EQ(e.message, "/textures/uTex/blob is 1, but the message carries 1 blob(s)");
  e = parse_fail({{"textures", {{"uTex", {{"blob", -1}}}}}}, blobs);
  EXPECT_EQ(e.path, "/textures/uTex/blob");
  e = parse_fail({{"textures", {{"uTex", {{"blob", "0"}}}}}}, blobs);
  EXPECT_EQ(e.path, "/textures/uTex/blob");
}

TEST(RequestTextures, WhatIsNotAPngIsImageDecode) {
  Bytes png = png_of(gradient(4, 4));
  Error e = parse_fail(blob_texture(), {Bytes{'h', 'e', 'l', 'l', 'o'}});
  EXPECT_EQ(e.code, ErrorCode::image_decode);
  EXPECT_EQ(e.path, "/textures/uTex/blob");
  EXPECT_EQ(e.message,
            "the texture of /textures/uTex/blob is not a PNG image (it does not start with the "
            "PNG signature)");
  e = parse_fail(blob_texture(), {Bytes{0xff, 0xd8, 0xff, 0xe0, 0, 16}});
  EXPECT_EQ(e.code, ErrorCode::image_decode);
  EXPECT_EQ(e.message,
            "the texture of /textures/uTex/blob is not a PNG image (it is a JPEG; only PNG is "
            "read)");
  e = parse_fail(blob_texture(), {Bytes{}});
  EXPECT_EQ(e.code, ErrorCode::image_decode);
  EXPECT_NE(e.message.find("(it is empty)"), std::string::npos) << e.message;
  // The signature and nothing else.
  e = parse_fail(blob_texture(), {Bytes(png.begin(), png.begin() + 8)});
  EXPECT_EQ(e.code, ErrorCode::image_decode);
  EXPECT_EQ(e.message,
            "the texture of /textures/uTex/blob is not a valid PNG image: its first chunk is not "
            "a 13-byte IHDR chunk");
  // A header that declares no pixels.
  Bytes zero = png;
  zero[16] = zero[17] = zero[18] = zero[19] = 0;
  e = parse_fail(blob_texture(), {zero});
  EXPECT_EQ(e.code, ErrorCode::image_decode);
  EXPECT_EQ(e.message,
            "the texture of /textures/uTex/blob is not a valid PNG image: its header declares 0 x "
            "4 pixels");
  // A sound header, corrupt data: the decoder's error, at the same pointer.
  Bytes corrupt = png;
  corrupt.resize(corrupt.size() - 20);
  corrupt.insert(corrupt.end(), 20, 0x5a);
  e = parse_fail(blob_texture(), {corrupt});
  EXPECT_EQ(e.code, ErrorCode::image_decode);
  EXPECT_EQ(e.path, "/textures/uTex/blob");
  EXPECT_EQ(e.message.rfind("the texture of /textures/uTex/blob: ", 0), 0u) << e.message;
  // The service goes on: the next request parses.
  EXPECT_TRUE(parse(blob_texture(), {png}).ok());
}

TEST(RequestTextures, WithoutDecodingOnlyTheHeaderIsChecked) {
  ParseContext header_only;
  header_only.decode_images = false;
  const Bytes png = png_of(gradient(6, 2));
  const Request r = parse_ok(blob_texture(), {png}, header_only);
  ASSERT_TRUE(r.scene.textures.contains("uTex"));
  EXPECT_EQ(r.scene.textures.at("uTex").image, nullptr);
  // What the header shows is refused all the same; corrupt pixel data waits for the decode.
  EXPECT_EQ(parse_fail(blob_texture(), {Bytes{'G', 'I', 'F', '8'}}, header_only).code,
            ErrorCode::image_decode);
  Bytes corrupt = png;
  corrupt.resize(corrupt.size() - 20);
  corrupt.insert(corrupt.end(), 20, 0x5a);
  EXPECT_TRUE(parse(blob_texture(), {corrupt}, header_only).ok());
  EXPECT_EQ(parse_fail(blob_texture(), {corrupt}).code, ErrorCode::image_decode);
}

TEST(RequestTextures, DecodedBytesAreBoundedByMaxAssetBytes) {
  const std::vector<Bytes> blobs{png_of(flat(32, 32)), png_of(flat(16, 16))};
  ASSERT_LT(blobs[0].size(), 1000u);
  const json two = {{"textures", {{"a", {{"blob", 0}}}, {"b", {{"blob", 1}}}}}};
  RequestLimits limits;
  limits.max_asset_bytes = 32 * 32 * 4 + 16 * 16 * 4;  // exactly both
  EXPECT_EQ(parse_ok(two, blobs, {}, limits).scene.textures.size(), 2u);
  limits.max_asset_bytes -= 1;
  Error e = parse_fail(two, blobs, {}, limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/textures/b/blob");
  EXPECT_EQ(e.message,
            "the textures decode to 5120 bytes of RGBA with /textures/b (16 x 16), over the limit "
            "of 5119 for all textures together (the server's --max-asset-bytes)");
  // Checked from the header, before decoding: the same without decoding.
  ParseContext header_only;
  header_only.decode_images = false;
  EXPECT_EQ(parse_fail(two, blobs, header_only, limits).code, ErrorCode::limit_exceeded);
  // The PNG itself is bounded too.
  limits.max_asset_bytes = blobs[0].size() - 1;
  e = parse_fail({{"textures", {{"a", {{"blob", 0}}}}}}, blobs, {}, limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/textures/a/blob");
  EXPECT_NE(e.message.find("--max-asset-bytes"), std::string::npos) << e.message;
}

TEST(RequestTextures, FilesResolveBeneathTheAssetRoot) {
  const AssetDir dir;
  const Image image = gradient(3, 2);
  dir.write("img/brick.png", png_of(image));
  dir.write("img/not.png", Bytes{'n', 'o'});
  const json file = {{"textures", {{"uTex", {{"file", "img/brick.png"}, {"filter", "nearest"}}}}}};
  const Request r = parse_ok(file, {}, dir.context());
  const Texture& t = r.scene.textures.at("uTex");
  ASSERT_NE(t.image, nullptr);
  EXPECT_EQ(t.image->rgba, image.rgba);
  EXPECT_EQ(t.mag_filter, TextureFilter::nearest);

  const auto file_texture = [](const std::string& path) {
    return json{{"textures", {{"uTex", {{"file", path}}}}}};
  };
  // No asset root: refused.
  Error e = parse_fail(file);
  EXPECT_EQ(e.code, ErrorCode::asset_denied);
  EXPECT_EQ(e.path, "/textures/uTex/file");
  EXPECT_EQ(e.message,
            "/textures/uTex/file names the file \"img/brick.png\", but file references are "
            "refused: the server has no asset root (start it with --asset-root DIR), or attach "
            "the texture as a blob");
  for (const char* outside :
       {"../brick.png", "/etc/passwd", "img/../img/brick.png", "file:a.png", "img", "img/"}) {
    e = parse_fail(file_texture(outside), {}, dir.context());
    EXPECT_EQ(e.code, ErrorCode::asset_denied) << outside << ": " << e.message;
    EXPECT_EQ(e.path, "/textures/uTex/file");
    EXPECT_EQ(e.message.rfind("the texture file of /textures/uTex/file: ", 0), 0u) << e.message;
  }
  fs::create_symlink("../../outside.png", dir.root / "img" / "out.png");
  EXPECT_EQ(parse_fail(file_texture("img/out.png"), {}, dir.context()).code,
            ErrorCode::asset_denied);
  e = parse_fail(file_texture("img/none.png"), {}, dir.context());
  EXPECT_EQ(e.code, ErrorCode::io_error);
  EXPECT_EQ(e.path, "/textures/uTex/file");
  EXPECT_EQ(e.message,
            "the texture file of /textures/uTex/file: no file \"img/none.png\" beneath the asset "
            "root");
  e = parse_fail(file_texture("img/not.png"), {}, dir.context());
  EXPECT_EQ(e.code, ErrorCode::image_decode);
  EXPECT_EQ(e.path, "/textures/uTex/file");
  EXPECT_EQ(e.message,
            "the texture of /textures/uTex/file is not a PNG image (it does not start with the "
            "PNG signature)");
  RequestLimits limits;
  limits.max_asset_bytes = 10;
  e = parse_fail(file, {}, dir.context(), limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/textures/uTex/file");
  EXPECT_NE(e.message.find("(the server's --max-asset-bytes)"), std::string::npos) << e.message;
}

// ---- materials -----------------------------------------------------------------------

/// Two textures and one textured triangle with texture coordinates.
json textured_request() {
  return {{"textures", {{"brick", {{"blob", 0}}}, {"wood", {{"blob", 0}}}}},
          {"materials", {{"wall", {{"texture", "brick"}}}}},
          {"objects",
           {{{"material", "wall"},
             {"mesh",
              {{"positions", {0, 0, 0, 1, 0, 0, 0, 1, 0}}, {"texcoords", {0, 0, 1, 0, 0, 1}}}}}}}};
}

TEST(RequestTextures, MaterialsNameATexture) {
  const std::vector<Bytes> blobs{png_of(gradient(2, 2))};
  Request r = parse_ok(textured_request(), blobs);
  EXPECT_EQ(r.scene.materials.at("wall").diffuse_texture, "brick");
  EXPECT_EQ(r.scene.materials.at("wall").diffuse_texture_transform, glm::dmat3(1.0));
  EXPECT_TRUE(r.warnings.empty());
  json j = textured_request();
  j["materials"]["wall"]["texture"] = nullptr;
  EXPECT_EQ(parse_ok(j, blobs).scene.materials.at("wall").diffuse_texture, "");

  j["materials"]["wall"]["texture"] = "brik";
  Error e = parse_fail(j, blobs);
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/materials/wall/texture");
  EXPECT_EQ(e.message,
            "unknown texture \"brik\" at /materials/wall/texture; textures: \"brick\" or "
            "\"wood\"; did you mean \"brick\"?");
  j.erase("textures");
  j["materials"]["wall"]["texture"] = "brick";
  e = parse_fail(j);
  EXPECT_EQ(e.path, "/materials/wall/texture");
  EXPECT_EQ(e.message,
            "unknown texture \"brick\" at /materials/wall/texture; the request has no "
            "\"textures\"");
  j["materials"]["wall"]["texture"] = 3;
  EXPECT_EQ(parse_fail(j).path, "/materials/wall/texture");
}

TEST(RequestTextures, TextureTransformIsKhrTextureTransform) {
  const std::vector<Bytes> blobs{png_of(gradient(2, 2))};
  json j = textured_request();
  // The extension's example: the lower left quadrant, turned by a quarter.
  j["materials"]["wall"]["texture_transform"] = {
      {"offset", {0, 1}}, {"rotation", std::numbers::pi / 2}, {"scale", {0.5, 0.5}}};
  const glm::dmat3 m = parse_ok(j, blobs).scene.materials.at("wall").diffuse_texture_transform;
  const auto map = [&m](double u, double v) { return m * glm::dvec3(u, v, 1.0); };
  const auto near = [](glm::dvec3 got, double u, double v) {
    return std::abs(got.x - u) < 1e-12 && std::abs(got.y - v) < 1e-12 && got.z == 1.0;
  };
  EXPECT_TRUE(near(map(0, 0), 0.0, 1.0));
  EXPECT_TRUE(near(map(1, 0), 0.0, 0.5));
  EXPECT_TRUE(near(map(0, 1), 0.5, 1.0));
  EXPECT_TRUE(near(map(1, 1), 0.5, 0.5));
  EXPECT_EQ(m, texture_transform({0.0, 1.0}, std::numbers::pi / 2, {0.5, 0.5}));
  // T * R * S exactly: scale first, then rotation, then offset.
  const double c = std::cos(0.3), s = std::sin(0.3);
  const glm::dmat3 t = texture_transform({0.25, -2.0}, 0.3, {2.0, 3.0});
  EXPECT_EQ(t, glm::dmat3(glm::dvec3(c * 2.0, -s * 2.0, 0.0), glm::dvec3(s * 3.0, c * 3.0, 0.0),
                          glm::dvec3(0.25, -2.0, 1.0)));
  j["materials"]["wall"]["texture_transform"] = {{"offset", {0.5, 0}}};
  EXPECT_EQ(parse_ok(j, blobs).scene.materials.at("wall").diffuse_texture_transform,
            glm::dmat3(glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0.5, 0, 1)));

  j["materials"]["wall"]["texture_transform"] = {{"offset", {0.5}}};
  EXPECT_EQ(parse_fail(j, blobs).path, "/materials/wall/texture_transform/offset");
  j["materials"]["wall"]["texture_transform"] = {{"rotation", "90"}};
  EXPECT_EQ(parse_fail(j, blobs).path, "/materials/wall/texture_transform/rotation");
  j["materials"]["wall"]["texture_transform"] = {{"scale", {1, 2, 3}}};
  EXPECT_EQ(parse_fail(j, blobs).path, "/materials/wall/texture_transform/scale");
  j["materials"]["wall"]["texture_transform"] = {{"rotaton", 1}};
  const Error e = parse_fail(j, blobs);
  EXPECT_EQ(e.path, "/materials/wall/texture_transform/rotaton");
  EXPECT_NE(e.message.find("did you mean \"rotation\""), std::string::npos) << e.message;
}

TEST(RequestTextures, WarningsForTexturesThatCannotApply) {
  const std::vector<Bytes> blobs{png_of(gradient(2, 2))};
  json j = textured_request();
  // A transform without a texture.
  j["materials"]["plain"] = {{"texture_transform", {{"rotation", 1}}}};
  Request r = parse_ok(j, blobs);
  EXPECT_EQ(r.warnings,
            (std::vector<std::string>{"/materials/plain/texture_transform: the material has no "
                                      "texture, so its transform does nothing"}));
  // A textured material on a mesh without texture coordinates is the renderer's warning
  // (it samples (0, 0)); parsing says nothing of it.
  j = textured_request();
  j["objects"][0]["mesh"].erase("texcoords");
  EXPECT_TRUE(parse_ok(j, blobs).warnings.empty());
}

// ---- inline meshes -------------------------------------------------------------------

json inline_mesh(json fields) {
  return {{"objects", {{{"mesh", std::move(fields)}}}}};
}

const InlineMesh& mesh_of(const Request& r) {
  return std::get<InlineMesh>(r.scene.objects.at(0).mesh);
}

TEST(RequestInlineMesh, Topologies) {
  const json square = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  Request r = parse_ok(inline_mesh({{"positions", square}, {"topology", "points"}}));
  EXPECT_EQ(mesh_of(r).topology, Topology::points);
  r = parse_ok(inline_mesh({{"positions", square}, {"topology", "lines"}}));
  EXPECT_EQ(mesh_of(r).topology, Topology::lines);
  r = parse_ok(inline_mesh({{"positions", square}, {"topology", "line_loop"}}));
  EXPECT_EQ(mesh_of(r).topology, Topology::line_loop);
  r = parse_ok(
      inline_mesh({{"positions", square}, {"topology", "line_strip"}, {"indices", {0, 2, 1}}}));
  EXPECT_EQ(mesh_of(r).topology, Topology::line_strip);
  EXPECT_EQ(mesh_of(r).indices, (std::vector<std::uint32_t>{0, 2, 1}));
  r = parse_ok(inline_mesh({{"positions", square}, {"indices", {0, 1, 2, 0, 2, 3}}}));
  EXPECT_EQ(mesh_of(r).topology, Topology::triangles);
  r = parse_ok(inline_mesh({{"positions", {0, 0, 0}}, {"topology", "points"}}));
  EXPECT_EQ(mesh_of(r).positions.size(), 3u);

  Error e = parse_fail(inline_mesh({{"positions", square}, {"topology", "line"}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/topology");
  EXPECT_NE(e.message.find("did you mean \"lines\""), std::string::npos) << e.message;
  e = parse_fail(inline_mesh({{"positions", square}, {"topology", "triangle_strip"}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/topology");
  // Counts per topology, with indices and without.
  e = parse_fail(
      inline_mesh({{"positions", square}, {"topology", "lines"}, {"indices", {0, 1, 2}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/indices");
  EXPECT_EQ(e.message,
            "/objects/0/mesh/indices must hold 2 indices per line (a non-zero multiple of 2), got "
            "3");
  e = parse_fail(inline_mesh({{"positions", square}, {"indices", {0, 1}}}));
  EXPECT_EQ(e.message,
            "/objects/0/mesh/indices must hold 3 indices per triangle (a non-zero multiple of 3), "
            "got 2");
  e = parse_fail(
      inline_mesh({{"positions", square}, {"topology", "line_strip"}, {"indices", {3}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/indices");
  EXPECT_EQ(e.message,
            "/objects/0/mesh/indices must hold at least 2 indices for \"line_strip\", got 1");
  e = parse_fail(
      inline_mesh({{"positions", square}, {"topology", "points"}, {"indices", json::array()}}));
  EXPECT_EQ(e.message, "/objects/0/mesh/indices must hold at least 1 index for \"points\", got 0");
  e = parse_fail(inline_mesh({{"positions", {0, 0, 0, 1, 0, 0, 2, 0, 0}}, {"topology", "lines"}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/positions");
  EXPECT_EQ(e.message,
            "without \"indices\", every 2 vertices of /objects/0/mesh/positions form a line, but "
            "it has 3 vertices");
  e = parse_fail(inline_mesh({{"positions", {0, 0, 0}}, {"topology", "line_loop"}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/positions");
  EXPECT_EQ(e.message,
            "a \"line_loop\" mesh needs at least 2 vertices, but /objects/0/mesh/positions has 1");
  e = parse_fail(inline_mesh({{"positions", square}, {"topology", "points"}, {"indices", {4}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/indices/0");
  // Only the topology: still an inline mesh, which needs positions.
  e = parse_fail(inline_mesh({{"topology", "points"}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/positions");
}

TEST(RequestInlineMesh, ColoursAndTexcoords) {
  const json triangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  Request r = parse_ok(inline_mesh({{"positions", triangle},
                                    {"colors", {1, 0, 0, 0, 1, 0, 0, 0, 0.5}},
                                    {"texcoords", {0, 0, 1, 0, 0, 1}}}));
  EXPECT_EQ(mesh_of(r).colors, (std::vector<double>{1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 0.5, 1}));
  EXPECT_EQ(mesh_of(r).texcoords, (std::vector<double>{0, 0, 1, 0, 0, 1}));
  r = parse_ok(inline_mesh(
      {{"positions", triangle}, {"colors", {1, 0, 0, 0.25, 0, 1, 0, 0.5, 0, 0, 1, 1}}}));
  EXPECT_EQ(mesh_of(r).colors, (std::vector<double>{1, 0, 0, 0.25, 0, 1, 0, 0.5, 0, 0, 1, 1}));
  EXPECT_TRUE(mesh_of(r).texcoords.empty());
  r = parse_ok(inline_mesh(
      {{"positions", triangle}, {"colors", json::array()}, {"texcoords", json::array()}}));
  EXPECT_TRUE(mesh_of(r).colors.empty());
  EXPECT_TRUE(mesh_of(r).texcoords.empty());
  // Texture coordinates outside [0, 1] are what wrap modes are for.
  EXPECT_TRUE(
      parse(inline_mesh({{"positions", triangle}, {"texcoords", {-1, 0, 2.5, 0, 0, 7}}})).ok());

  Error e = parse_fail(inline_mesh({{"positions", triangle}, {"colors", {1, 0, 0, 1, 0}}}));
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/objects/0/mesh/colors");
  EXPECT_EQ(e.message,
            "/objects/0/mesh/colors must be empty or hold 3 (RGB) or 4 (RGBA) numbers per vertex "
            "(9 or 12 numbers for 3 vertices), got 5");
  e = parse_fail(inline_mesh({{"positions", triangle}, {"colors", {1, 0, 0, 0, 1.5, 0, 0, 0, 1}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/colors/4");
  EXPECT_EQ(e.message, "/objects/0/mesh/colors/4 must be in [0, 1], got 1.5");
  e = parse_fail(
      inline_mesh({{"positions", triangle}, {"colors", {1, 0, 0, 0, -0.5, 0, 0, 0, 1}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/colors/4");
  e = parse_fail(inline_mesh({{"positions", triangle}, {"colors", {1, 0, 0, 0, "1", 0, 0, 0, 1}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/colors/4");
  e = parse_fail(inline_mesh({{"positions", triangle}, {"texcoords", {0, 0, 1, 0}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/texcoords");
  EXPECT_EQ(
      e.message,
      "/objects/0/mesh/texcoords must be empty or hold one u, v per vertex (6 numbers), got 4");
  e = parse_fail(inline_mesh({{"positions", triangle}, {"uvs", {0, 0, 1, 0, 0, 1}}}));
  EXPECT_EQ(e.path, "/objects/0/mesh/uvs");
}

TEST(RequestInlineMesh, LinesAndPointsCountAgainstTheTriangleLimit) {
  RequestLimits limits;
  limits.max_triangles = 3;
  const json four = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  // 4 points, 4 segments of a loop, 3 of a strip, 2 lines.
  Error e = parse_fail(inline_mesh({{"positions", four}, {"topology", "points"}}), {}, {}, limits);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/objects");
  EXPECT_EQ(e.message,
            "the scene has 4 primitives (triangles, lines and points), over the limit of 3 (the "
            "server's --max-triangles)");
  EXPECT_EQ(
      parse_fail(inline_mesh({{"positions", four}, {"topology", "line_loop"}}), {}, {}, limits)
          .code,
      ErrorCode::limit_exceeded);
  EXPECT_TRUE(
      parse(inline_mesh({{"positions", four}, {"topology", "line_strip"}}), {}, {}, limits).ok());
  EXPECT_TRUE(
      parse(inline_mesh({{"positions", four}, {"topology", "lines"}}), {}, {}, limits).ok());
  limits.max_triangles = 1;
  e = parse_fail(inline_mesh({{"positions", four}, {"topology", "lines"}}), {}, {}, limits);
  EXPECT_EQ(e.message,
            "the scene has 2 primitives (triangles, lines and points), over the limit of 1 (the "
            "server's --max-triangles)");
  e = parse_fail(inline_mesh({{"positions", four}, {"indices", {0, 1, 2, 0, 2, 3}}}), {}, {},
                 limits);
  EXPECT_EQ(e.message,
            "the scene has 2 triangles, over the limit of 1 (the server's --max-triangles)");
}

// ---- exposure and camera fit ---------------------------------------------------------

TEST(RequestScene, Exposure) {
  EXPECT_EQ(parse_ok(json::object()).scene.exposure, 1.0);
  EXPECT_EQ(parse_ok({{"exposure", 0.25}}).scene.exposure, 0.25);
  EXPECT_EQ(parse_ok({{"exposure", 0}}).scene.exposure, 0.0);
  EXPECT_EQ(parse_ok({{"exposure", 40}}).scene.exposure, 40.0);
  Error e = parse_fail({{"exposure", -0.5}});
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/exposure");
  e = parse_fail({{"exposure", "2"}});
  EXPECT_EQ(e.path, "/exposure");
  e = parse_fail({{"exposre", 2}});
  EXPECT_EQ(e.path, "/exposre");
  EXPECT_NE(e.message.find("did you mean \"exposure\""), std::string::npos) << e.message;
}

TEST(RequestScene, CameraFit) {
  EXPECT_FALSE(parse_ok(json::object()).scene.camera.fit);
  Request r = parse_ok({{"camera", {{"fit", true}, {"eye", {1, 2, 3}}, {"fov_y_deg", 30}}}});
  EXPECT_TRUE(r.scene.camera.fit);
  EXPECT_EQ(r.scene.camera.eye, glm::dvec3(1, 2, 3));
  EXPECT_EQ(r.scene.camera.fov_y_deg, 30.0);
  EXPECT_FALSE(parse_ok({{"camera", {{"fit", false}, {"near", 1}}}}).scene.camera.fit);
  // A perspective fit leaves ortho_height alone; an orthographic one fits it.
  EXPECT_TRUE(parse({{"camera", {{"fit", true}, {"ortho_height", 3}}}}).ok());
  r = parse_ok({{"camera", {{"fit", true}, {"projection", "orthographic"}}}});
  EXPECT_TRUE(r.scene.camera.fit);
  EXPECT_EQ(r.scene.camera.projection, Projection::orthographic);

  Error e = parse_fail({{"camera", {{"fit", 1}}}});
  EXPECT_EQ(e.path, "/camera/fit");
  e = parse_fail({{"camera", {{"fit", true}, {"near", 0.5}}}});
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.path, "/camera/near");
  EXPECT_EQ(e.message,
            "/camera/near: with \"fit\", near and far are computed from the bounds of the scene; "
            "leave near out");
  e = parse_fail({{"camera", {{"fit", true}, {"far", 50}}}});
  EXPECT_EQ(e.path, "/camera/far");
  e = parse_fail(
      {{"camera", {{"fit", true}, {"projection", "orthographic"}, {"ortho_height", 4}}}});
  EXPECT_EQ(e.path, "/camera/ortho_height");
  EXPECT_EQ(e.message,
            "/camera/ortho_height: with \"fit\", ortho_height is computed from the bounds of the "
            "scene; leave ortho_height out");
  // The direction still comes from eye and target, so they must differ.
  e = parse_fail({{"camera", {{"fit", true}, {"eye", {0, 0, 0}}}}});
  EXPECT_EQ(e.path, "/camera/target");
}

}  // namespace
}  // namespace shadepipe::server
