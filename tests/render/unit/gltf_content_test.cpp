// load_gltf on what modellers put in assets beyond triangles: POINTS and LINES primitives,
// COLOR_0 and TEXCOORD_0, base colour textures (PNG images in bufferViews, data: URIs and
// files, their samplers and KHR_texture_transform), the warnings for what is not drawn, and
// the rule that exposes KHR_lights_punctual's physical units, checked on the loaded values
// and on pixels of the float64 reference renderer against a hand computation. Every asset
// and image is written here.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <shadepipe/gltf.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/reference.hpp>

#include "gltf_builder.hpp"
#include "gltf_loading.hpp"

namespace shadepipe {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::bytes_of;
using testing::GltfBuilder;

using testing::load_fail;
using testing::load_ok;

const std::vector<float> kQuad = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};

std::vector<double> doubles(const std::vector<float>& v) {
  return std::vector<double>(v.begin(), v.end());
}

// ---- points and lines ----------------------------------------------------------------

TEST(GltfContent, PointsAndLinesKeepTheirTopology) {
  GltfBuilder b;
  const int pos = b.add_vec3(kQuad);
  const int idx = b.add_u16_indices({0, 1, 1, 2});
  const json attributes = {{"POSITION", pos}};
  const int points = b.add_primitive({{"attributes", attributes}, {"mode", 0}});
  const int lines = b.add_primitive({{"attributes", attributes}, {"indices", idx}, {"mode", 1}});
  const int loop = b.add_primitive({{"attributes", attributes}, {"mode", 2}});
  const int strip = b.add_primitive({{"attributes", attributes}, {"mode", 3}});
  for (const int m : {points, lines, loop, strip}) b.add_node({{"mesh", m}});
  b.add_scene({0, 1, 2, 3});
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.objects.size(), 4u);
  const Topology expected[] = {Topology::points, Topology::lines, Topology::line_loop,
                               Topology::line_strip};
  for (std::size_t i = 0; i < 4; ++i) {
    const InlineMesh& m = s.objects[i].mesh_data;
    EXPECT_EQ(m.topology, expected[i]) << i;
    EXPECT_EQ(m.positions, doubles(kQuad)) << i;  // as stored, never de-indexed
    EXPECT_TRUE(m.normals.empty()) << i;
  }
  EXPECT_TRUE(s.objects[0].mesh_data.indices.empty());
  EXPECT_EQ(s.objects[1].mesh_data.indices, (std::vector<std::uint32_t>{0, 1, 1, 2}));
  EXPECT_TRUE(s.objects[2].mesh_data.indices.empty());
  EXPECT_TRUE(s.warnings.empty());

  // The triangle limit counts points and segments: 4 + 2 + 4 (a loop closes) + 3 = 13.
  GltfOptions o;
  o.limits.max_triangles = 13;
  EXPECT_TRUE(load_gltf(b.glb(), o).ok());
  o.limits.max_triangles = 12;
  const Error e = load_fail(b.glb(), o);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.message,
            "the glTF scene has more than 12 triangles (the limit; points and line segments "
            "count as one each)");
}

TEST(GltfContent, LinesNeedWholeSegments) {
  for (const auto& [mode, count, message] :
       {std::tuple{1, 3, "/meshes/0/primitives/0: LINES needs an even number of vertices, got 3"},
        std::tuple{3, 1, "/meshes/0/primitives/0: has fewer than 2 vertices: no line to draw"},
        std::tuple{2, 1, "/meshes/0/primitives/0: has fewer than 2 vertices: no line to draw"}}) {
    GltfBuilder b;
    const std::vector<float> v(kQuad.begin(), kQuad.begin() + 3 * count);
    b.add_node({{"mesh", b.add_primitive(
                             {{"attributes", {{"POSITION", b.add_vec3(v)}}}, {"mode", mode}})}});
    const Error e = load_fail(b.glb());
    EXPECT_EQ(e.code, ErrorCode::invalid_gltf) << mode;
    EXPECT_EQ(e.path, "/meshes/0/primitives/0") << mode;
    EXPECT_EQ(e.message, message);
  }
}

// ---- vertex colours and texture coordinates ------------------------------------------

/// A triangle (positions 0..2 of kQuad) with the given extra attributes.
GltfBuilder triangle_with(const std::function<json(GltfBuilder&)>& attributes,
                          bool normals = true) {
  GltfBuilder b;
  json a = attributes(b);
  a["POSITION"] = b.add_vec3({0, 0, 0, 1, 0, 0, 1, 1, 0});
  if (normals) a["NORMAL"] = b.add_vec3({0, 0, 1, 0, 0, 1, 0, 0, 1});
  b.add_node({{"mesh", b.add_primitive({{"attributes", a}})}});
  return b;
}

TEST(GltfContent, VertexColoursBecomeRgbaInZeroToOne) {
  const GltfScene f =
      load_ok(triangle_with([](GltfBuilder& b) {
                return json{{"COLOR_0", b.add_vec3({1, 0, 0, 0, 1, 0, 1.5f, -0.5f, 0.25f})}};
              }).glb());
  ASSERT_EQ(f.objects.size(), 1u);
  EXPECT_EQ(f.objects[0].mesh_data.colors,
            (std::vector<double>{1, 0, 0, 1, 0, 1, 0, 1, 1, 0, 0.25, 1}));  // clamped, alpha 1

  const GltfScene u8 =
      load_ok(triangle_with([](GltfBuilder& b) {
                const std::vector<std::uint8_t> c = {255, 0, 0, 255, 0, 51, 0, 128, 0, 0, 255, 0};
                return json{{"COLOR_0", b.add_array(c, 5121, "VEC4", 4, true)}};
              }).glb());
  EXPECT_EQ(u8.objects.at(0).mesh_data.colors,
            (std::vector<double>{1, 0, 0, 1, 0, 0.2, 0, 128 / 255.0, 0, 0, 1, 0}));

  const GltfScene u16 =
      load_ok(triangle_with([](GltfBuilder& b) {
                const std::vector<std::uint16_t> c = {65535, 0, 0, 0, 65535, 0, 0, 0, 65535};
                return json{{"COLOR_0", b.add_array(c, 5123, "VEC3", 3, true)}};
              }).glb());
  EXPECT_EQ(u16.objects.at(0).mesh_data.colors,
            (std::vector<double>{1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1}));

  // Without normals the corners are unshared (flat normals); their colours go with them.
  GltfBuilder flat;
  const int pos = flat.add_vec3({0, 0, 0, 1, 0, 0, 1, 1, 0});
  const int col = flat.add_vec3({1, 0, 0, 0, 1, 0, 0, 0, 1});
  const int idx = flat.add_u16_indices({2, 1, 0});
  flat.add_node({{"mesh", flat.add_primitive({{"attributes", {{"POSITION", pos}, {"COLOR_0", col}}},
                                              {"indices", idx}})}});
  const InlineMesh m = load_ok(flat.glb()).objects.at(0).mesh_data;
  EXPECT_EQ(m.positions, (std::vector<double>{1, 1, 0, 1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(m.colors, (std::vector<double>{0, 0, 1, 1, 0, 1, 0, 1, 1, 0, 0, 1}));
}

TEST(GltfContent, VertexColoursOfTheWrongKindAreInvalid) {
  struct Case {
    std::function<json(GltfBuilder&)> attributes;
    std::string path, message;
  };
  const std::vector<std::uint8_t> bytes(12, 7);
  const Case cases[] = {
      {[&](GltfBuilder& b) {
         return json{{"COLOR_0", b.add_array(bytes, 5121, "VEC4", 4)}};
       },
       "/accessors/0/normalized",
       "/accessors/0/normalized: COLOR_0 of UNSIGNED_BYTE or UNSIGNED_SHORT must be normalized"},
      {[&](GltfBuilder& b) {
         return json{{"COLOR_0", b.add_array(bytes, 5120, "VEC4", 4, true)}};
       },
       "/accessors/0/componentType",
       "/accessors/0/componentType: COLOR_0 must be FLOAT, UNSIGNED_BYTE or UNSIGNED_SHORT, got "
       "5120"},
      {[&](GltfBuilder& b) {
         return json{{"COLOR_0", b.add_array(std::vector<float>(6, 0.5f), 5126, "VEC2", 2)}};
       },
       "/accessors/0/type", "/accessors/0/type: is VEC2, but COLOR_0 must be VEC3 or VEC4"},
      {[&](GltfBuilder& b) {
         return json{{"COLOR_0", b.add_vec3({1, 0, 0, 0, 1, 0})}};
       },
       "/meshes/0/primitives/0/attributes/COLOR_0",
       "/meshes/0/primitives/0/attributes/COLOR_0: has 2 elements but POSITION has 3"},
      {[&](GltfBuilder& b) {
         return json{{"TEXCOORD_0", b.add_array(std::vector<float>(4, 0.5f), 5126, "VEC2", 2)}};
       },
       "/meshes/0/primitives/0/attributes/TEXCOORD_0",
       "/meshes/0/primitives/0/attributes/TEXCOORD_0: has 2 elements but POSITION has 3"},
  };
  for (const Case& c : cases) {
    const Error e = load_fail(triangle_with(c.attributes).glb());
    EXPECT_EQ(e.code, ErrorCode::invalid_gltf) << c.path;
    EXPECT_EQ(e.path, c.path);
    EXPECT_EQ(e.message, c.message);
  }
}

TEST(GltfContent, TexcoordsAreReadAsStored) {
  const GltfScene f =
      load_ok(triangle_with([](GltfBuilder& b) {
                return json{{"TEXCOORD_0", b.add_array(std::vector<float>{0, 0, 1, 0, 0.5f, 2},
                                                       5126, "VEC2", 2)}};
              }).glb());
  EXPECT_EQ(f.objects.at(0).mesh_data.texcoords, (std::vector<double>{0, 0, 1, 0, 0.5, 2}));
  const GltfScene q = load_ok(
      triangle_with([](GltfBuilder& b) {
        return json{{"TEXCOORD_0", b.add_array(std::vector<std::uint8_t>{0, 0, 255, 0, 51, 255},
                                               5121, "VEC2", 2, true)}};
      }).glb());
  EXPECT_EQ(q.objects.at(0).mesh_data.texcoords, (std::vector<double>{0, 0, 1, 0, 0.2, 1}));
}

// ---- textures ------------------------------------------------------------------------

/// A 2 x 2 RGBA image: red, green / blue, half-transparent white.
Image checker() {
  Image im;
  im.width = im.height = 2;
  im.rgba = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128};
  return im;
}

std::vector<std::uint8_t> png_of(const Image& im) {
  auto png = encode_png(im);
  EXPECT_TRUE(png.ok());
  return png.ok() ? png.value() : std::vector<std::uint8_t>{};
}

/// A textured triangle: material "Tex" (white, metallic 0) whose baseColorTexture is texture
/// 0 (named "checker") of image `image` (-1: none added) with `sampler` (-1: none).
GltfBuilder textured(const std::function<int(GltfBuilder&)>& image, json texture_info = json{},
                     json sampler = nullptr) {
  GltfBuilder b = triangle_with([](GltfBuilder& g) {
    return json{{"TEXCOORD_0", g.add_array(std::vector<float>{0, 0, 1, 0, 1, 1}, 5126, "VEC2", 2)}};
  });
  json texture = {{"name", "checker"}};
  const int source = image(b);
  if (source >= 0) texture["source"] = source;
  if (!sampler.is_null()) texture["sampler"] = b.add_sampler(sampler);
  b.add_texture(texture);
  texture_info["index"] = 0;
  b.add_material({{"name", "Tex"},
                  {"pbrMetallicRoughness",
                   {{"baseColorFactor", {1, 1, 1, 1}},
                    {"metallicFactor", 0},
                    {"baseColorTexture", texture_info}}}});
  b.doc["meshes"][0]["primitives"][0]["material"] = 0;
  return b;
}

int png_image(GltfBuilder& b) {
  return b.add_image(png_of(checker()), "image/png");
}

TEST(GltfContent, BaseColourTextureWithItsSamplerAndTransform) {
  json info = {
      {"extensions",
       {{"KHR_texture_transform",
         {{"offset", {0.5, 0.25}}, {"rotation", std::numbers::pi / 2}, {"scale", {2, 3}}}}}}};
  GltfBuilder b =
      textured(png_image, info,
               {{"magFilter", 9728}, {"minFilter", 9986}, {"wrapS", 33071}, {"wrapT", 33648}});
  b.doc["extensionsUsed"] = {"KHR_texture_transform"};
  const GltfScene s = load_ok(b.glb());
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.at(0);
  ASSERT_EQ(s.textures.count("checker"), 1u);
  const Texture& t = s.textures.at("checker");
  ASSERT_TRUE(t.image);
  EXPECT_EQ(t.image->width, 2);
  EXPECT_EQ(t.image->height, 2);
  EXPECT_EQ(t.image->rgba, checker().rgba);
  EXPECT_EQ(t.wrap_s, TextureWrap::clamp_to_edge);
  EXPECT_EQ(t.wrap_t, TextureWrap::mirrored_repeat);
  EXPECT_EQ(t.mag_filter, TextureFilter::nearest);
  EXPECT_EQ(t.min_filter, TextureFilter::nearest);
  EXPECT_TRUE(t.mipmaps);  // NEAREST_MIPMAP_LINEAR
  const Material& m = s.materials.at("Tex");
  EXPECT_EQ(m.diffuse_texture, "checker");
  // T * R * S: (1, 0) scales to (2, 0), turns to (0, -2) (R = [cos sin; -sin cos]), moves to
  // (0.5, -1.75); (0, 1) to (0, 3), (3, 0), (3.5, 0.25).
  const glm::dvec3 a = m.diffuse_texture_transform * glm::dvec3(1, 0, 1);
  const glm::dvec3 c = m.diffuse_texture_transform * glm::dvec3(0, 1, 1);
  EXPECT_NEAR(a.x, 0.5, 1e-12);
  EXPECT_NEAR(a.y, -1.75, 1e-12);
  EXPECT_EQ(a.z, 1.0);
  EXPECT_NEAR(c.x, 3.5, 1e-12);
  EXPECT_NEAR(c.y, 0.25, 1e-12);
  EXPECT_EQ(s.objects.at(0).mesh_data.texcoords, (std::vector<double>{0, 0, 1, 0, 1, 1}));

  // The extension's own example: offset [0, 1], rotation pi/2, scale [0.5, 0.5] shows the
  // lower left quadrant of the image (v grows downwards), turned clockwise by 90 degrees.
  const GltfScene example = load_ok(
      textured(
          png_image,
          {{"extensions",
            {{"KHR_texture_transform",
              {{"offset", {0, 1}}, {"rotation", std::numbers::pi / 2}, {"scale", {0.5, 0.5}}}}}}})
          .glb());
  const glm::dmat3 quadrant = example.materials.at("Tex").diffuse_texture_transform;
  const glm::dvec2 corners[4][2] = {
      {{0, 0}, {0, 1}}, {{1, 0}, {0, 0.5}}, {{0, 1}, {0.5, 1}}, {{1, 1}, {0.5, 0.5}}};
  for (const auto& [from, to] : corners) {
    const glm::dvec3 at = quadrant * glm::dvec3(from, 1.0);
    EXPECT_NEAR(at.x, to.x, 1e-12) << from.x << ", " << from.y;
    EXPECT_NEAR(at.y, to.y, 1e-12) << from.x << ", " << from.y;
  }

  // glTF's default sampler: repeat, and Texture's filters (linear, mipmapped).
  const GltfScene d = load_ok(textured(png_image).glb());
  const Texture& dt = d.textures.at("checker");
  EXPECT_EQ(dt.wrap_s, TextureWrap::repeat);
  EXPECT_EQ(dt.wrap_t, TextureWrap::repeat);
  EXPECT_EQ(dt.mag_filter, TextureFilter::linear);
  EXPECT_EQ(dt.min_filter, TextureFilter::linear);
  EXPECT_TRUE(dt.mipmaps);
  EXPECT_EQ(d.materials.at("Tex").diffuse_texture_transform, glm::dmat3(1.0));
  const GltfScene plain = load_ok(textured(png_image, json{}, {{"minFilter", 9729}}).glb());
  EXPECT_FALSE(plain.textures.at("checker").mipmaps);
}

TEST(GltfContent, TextureImagesComeFromDataUrisAndFilesBeneathTheRoot) {
  const std::vector<std::uint8_t> png = png_of(checker());
  const GltfScene d = load_ok(
      textured([&](GltfBuilder& b) {
        b.doc["images"].push_back({{"uri", "data:image/png;base64," + testing::base64(png)}});
        return 0;
      }).glb());
  EXPECT_EQ(d.textures.at("checker").image->rgba, checker().rgba);

  std::string tmpl = (fs::temp_directory_path() / "shadepipe-gltf-tex-XXXXXX").string();
  const fs::path dir = ::mkdtemp(tmpl.data());
  fs::create_directories(dir / "models" / "tex");
  const auto write = [&](const fs::path& p, const std::vector<std::uint8_t>& bytes) {
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  };
  write(dir / "models" / "tex" / "checker.png", png);
  const GltfBuilder file = textured([](GltfBuilder& b) {
    b.doc["images"].push_back({{"uri", "tex/checker%2Epng"}});  // percent-decoded, as buffers
    return 0;
  });
  write(dir / "models" / "a.gltf", bytes_of(file.gltf()));
  GltfOptions o;
  o.asset_root = dir.string();
  auto f = load_gltf_file("models/a.gltf", o);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f->textures.at("checker").image->rgba, checker().rgba);

  // The cache revalidates against the image file too.
  GltfCache cache;
  ASSERT_TRUE(cache.load_file("models/a.gltf", o).ok());
  ASSERT_TRUE(cache.load_file("models/a.gltf", o).ok());
  EXPECT_EQ(cache.hits(), 1u);
  Image other = checker();
  other.rgba[0] = 7;
  other.width = 1;
  other.height = 4;
  write(dir / "models" / "tex" / "checker.png", png_of(other));
  auto again = cache.load_file("models/a.gltf", o);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(cache.misses(), 2u);
  EXPECT_EQ((*again)->textures.at("checker").image->rgba[0], 7);

  // Without a root, and out of it, the image is refused like a buffer.
  const Error none = load_fail(bytes_of(file.gltf()));
  EXPECT_EQ(none.code, ErrorCode::asset_denied);
  EXPECT_EQ(none.path, "/images/0/uri");
  const GltfBuilder out = textured([](GltfBuilder& b) {
    b.doc["images"].push_back({{"uri", "%2e%2e/secret.png"}});
    return 0;
  });
  o.base_dir = "models";
  const Error denied = load_fail(bytes_of(out.gltf()), o);
  EXPECT_EQ(denied.code, ErrorCode::asset_denied);
  EXPECT_EQ(denied.path, "/images/0/uri");
  const GltfBuilder missing = textured([](GltfBuilder& b) {
    b.doc["images"].push_back({{"uri", "tex/none.png"}});
    return 0;
  });
  EXPECT_EQ(load_fail(bytes_of(missing.gltf()), o).code, ErrorCode::io_error);
  fs::remove_all(dir);
}

TEST(GltfContent, ImagesNoMaterialUsesAreNeverOpened) {
  GltfBuilder b = textured(png_image);
  b.doc["images"].push_back({{"uri", "../../etc/hostname"}});
  b.doc["images"].push_back({{"uri", "data:text/plain,not base64"}});
  const GltfScene s = load_ok(b.glb());
  EXPECT_EQ(s.textures.size(), 1u);
  EXPECT_TRUE(s.warnings.empty());
}

TEST(GltfContent, JpegAndOtherImagesAreLeftOutWithAWarning) {
  const GltfScene j =
      load_ok(textured([](GltfBuilder& b) {
                return b.add_image({0xFF, 0xD8, 0xFF, 0xE0, 0, 16, 'J', 'F'}, "image/jpeg");
              }).glb());
  EXPECT_TRUE(j.textures.empty());
  EXPECT_EQ(j.materials.at("Tex").diffuse_texture, "");
  EXPECT_EQ(j.warnings, (std::vector<std::string>{
                            "glTF /images/0: the image is a JPEG (mimeType \"image/jpeg\"), and "
                            "only PNG images are decoded: the textures using it are left out "
                            "(their materials keep their factors)"}));
  const GltfScene w =
      load_ok(textured([](GltfBuilder& b) {
                b.doc["images"].push_back({{"uri", "data:image/webp;base64," +
                                                       testing::base64(bytes_of("RIFF0000WEBP"))}});
                return 0;
              }).glb());
  EXPECT_EQ(w.warnings, (std::vector<std::string>{
                            "glTF /images/0: the image is not a PNG, and only PNG images are "
                            "decoded: the textures using it are left out (their materials keep "
                            "their factors)"}));
  // A texture with only an extension's source (KHR_texture_basisu, EXT_texture_webp).
  const GltfScene x = load_ok(textured([](GltfBuilder&) { return -1; }).glb());
  EXPECT_EQ(x.warnings, (std::vector<std::string>{
                            "glTF /textures/0: the texture has no PNG or JPEG source (only an "
                            "extension's), so it is left out"}));
}

TEST(GltfContent, DecodedImagesStayWithinTheLimit) {
  GltfBuilder b = textured(png_image);
  // A second texture of the same image: decoded once, counted once.
  b.doc["textures"].push_back({{"source", 0}});
  b.add_material({{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 1}}}}}});
  GltfOptions o;
  o.limits.max_texture_bytes = 16;  // 2 x 2 x 4
  const GltfScene s = load_ok(b.glb(), o);
  EXPECT_EQ(s.textures.size(), 2u);
  EXPECT_EQ(s.textures.at("checker").image, s.textures.at("1").image);
  o.limits.max_texture_bytes = 15;
  const Error e = load_fail(b.glb(), o);
  EXPECT_EQ(e.code, ErrorCode::limit_exceeded);
  EXPECT_EQ(e.path, "/images/0");
  EXPECT_EQ(e.message,
            "/images/0: the image is 2 x 2, which brings the asset's decoded images to more than "
            "15 bytes (the limit on texture bytes)");

  // A 261 KB PNG whose header claims 16384 x 16384 RGBA (1 GiB decoded) is refused before
  // libpng allocates anything.
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const auto be32 = [&](std::uint32_t v) {
    for (int i = 3; i >= 0; --i) png.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  be32(13);
  png.insert(png.end(), {'I', 'H', 'D', 'R'});
  be32(16384);
  be32(16384);
  png.insert(png.end(), {8, 6, 0, 0, 0, 0, 0, 0, 0});
  png.resize(261 * 1024, 0x78);
  const Error big =
      load_fail(textured([&](GltfBuilder& g) { return g.add_image(png, "image/png"); }).glb());
  EXPECT_EQ(big.code, ErrorCode::limit_exceeded);
  // Within the limit but corrupt: the decoder's message, at the image.
  png[19] = 4;  // 4 x 16384: 256 KiB decoded
  png[18] = 0;
  png[17] = 0;
  png[16] = 0;
  const Error corrupt =
      load_fail(textured([&](GltfBuilder& g) { return g.add_image(png, "image/png"); }).glb());
  EXPECT_EQ(corrupt.code, ErrorCode::invalid_gltf);
  EXPECT_EQ(corrupt.path, "/images/0");
  EXPECT_TRUE(corrupt.message.starts_with("/images/0: the PNG does not decode: "))
      << corrupt.message;
}

TEST(GltfContent, WithoutDecodingOnlyTheHeadersAreChecked) {
  // What the server's supervisor does: the texture is there, its image is not decoded.
  GltfOptions o;
  o.decode_images = false;
  const GltfScene s = load_ok(textured(png_image).glb(), o);
  ASSERT_EQ(s.textures.count("checker"), 1u);
  EXPECT_EQ(s.textures.at("checker").image, nullptr);
  EXPECT_EQ(s.materials.at("Tex").diffuse_texture, "checker");
  // A PNG whose data is broken passes; its size still counts against the limit.
  std::vector<std::uint8_t> png = png_of(checker());
  png.resize(40);
  const auto broken = textured([&](GltfBuilder& g) { return g.add_image(png, "image/png"); }).glb();
  EXPECT_TRUE(load_gltf(broken, o).ok());
  EXPECT_EQ(load_fail(broken).code, ErrorCode::invalid_gltf);
  o.limits.max_texture_bytes = 15;
  EXPECT_EQ(load_fail(broken, o).code, ErrorCode::limit_exceeded);
  // The cache tells the two apart.
  GltfCache cache;
  const auto bytes = textured(png_image).glb();
  o.limits.max_texture_bytes = 16;
  ASSERT_TRUE(cache.load(bytes, o).ok());
  auto decoded = cache.load(bytes, GltfOptions{});
  ASSERT_TRUE(decoded.ok());
  EXPECT_NE((*decoded)->textures.at("checker").image, nullptr);
  EXPECT_EQ(cache.misses(), 2u);
}

TEST(GltfContent, Base64IsStrict) {
  using gltf_base64 = std::optional<std::vector<std::uint8_t>>;
  const auto decode = [](std::string_view s) -> gltf_base64 {
    GltfBuilder b = textured([&](GltfBuilder& g) {
      g.doc["images"].push_back({{"uri", "data:image/png;base64," + std::string(s)}});
      return 0;
    });
    auto r = load_gltf(b.glb(), {});
    if (!r) return std::nullopt;
    return r->textures.at("checker").image->rgba;
  };
  const std::string good = testing::base64(png_of(checker()));
  EXPECT_EQ(decode(good), checker().rgba);
  EXPECT_FALSE(decode(good + "!"));
  EXPECT_FALSE(decode(good.substr(0, 8) + "\n" + good.substr(8)));
}

// ---- what is left out ----------------------------------------------------------------

TEST(GltfContent, WarningsNameWhatIsNotDrawnWithItsPointer) {
  GltfBuilder b = textured(png_image, {{"texCoord", 1}});
  b.doc["materials"][0]["normalTexture"] = {{"index", 0}};
  b.doc["materials"][0]["occlusionTexture"] = {{"index", 0}};
  b.doc["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] = {{"index", 0}};
  b.doc["meshes"][0]["primitives"][0]["targets"] = {
      {{"POSITION", b.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]}}};
  b.doc["nodes"][0]["skin"] = 0;
  b.doc["skins"] = {{{"joints", {0}}}};
  b.doc["animations"] = json::array();
  for (int i = 0; i < 5; ++i) b.doc["animations"].push_back({{"channels", json::array()}});
  b.doc["extensionsUsed"] = {"KHR_lights_punctual", "KHR_materials_clearcoat",
                             "KHR_texture_basisu"};
  const GltfScene s = load_ok(b.glb());
  EXPECT_EQ(s.warnings,
            (std::vector<std::string>{
                "glTF /animations/0, /animations/1, /animations/2 and 2 more: animations are not "
                "played; the asset is drawn in its rest pose",
                "glTF /extensionsUsed/1: the extension \"KHR_materials_clearcoat\" is not "
                "supported; what it adds to the asset is left out",
                "glTF /extensionsUsed/2: the extension \"KHR_texture_basisu\" is not supported; "
                "what it adds to the asset is left out",
                "glTF /materials/0/pbrMetallicRoughness/metallicRoughnessTexture, "
                "/materials/0/normalTexture and /materials/0/occlusionTexture: the texture is not "
                "applied (only base colour textures are drawn)",
                "glTF /materials/0/pbrMetallicRoughness/baseColorTexture: the texture reads "
                "TEXCOORD_1, and only TEXCOORD_0 is read: it is left out (the material keeps its "
                "factors)",
                "glTF /nodes/0/skin: the skin is not applied; the mesh is drawn in its bind pose",
                "glTF /meshes/0/primitives/0/targets: morph targets are not applied; the base "
                "shape is drawn"}));
  EXPECT_EQ(s.materials.at("Tex").diffuse_texture, "");

  // KHR_texture_transform's texCoord overrides the textureInfo's, both ways.
  const GltfScene o =
      load_ok(textured(png_image, {{"texCoord", 1},
                                   {"extensions", {{"KHR_texture_transform", {{"texCoord", 0}}}}}})
                  .glb());
  EXPECT_EQ(o.materials.at("Tex").diffuse_texture, "checker");
  const GltfScene t = load_ok(
      textured(png_image, {{"extensions", {{"KHR_texture_transform", {{"texCoord", 2}}}}}}).glb());
  EXPECT_EQ(t.materials.at("Tex").diffuse_texture, "");
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_TRUE(t.warnings[0].find("TEXCOORD_2") != std::string::npos) << t.warnings[0];

  // A textured material on a primitive without TEXCOORD_0, and MASK with a texture.
  GltfBuilder bare = textured(png_image);
  bare.doc["meshes"][0]["primitives"][0]["attributes"].erase("TEXCOORD_0");
  bare.doc["materials"][0]["alphaMode"] = "MASK";
  EXPECT_EQ(load_ok(bare.glb()).warnings,
            (std::vector<std::string>{
                "glTF /materials/0/alphaMode: MASK cuts by baseColorFactor's alpha only, not by "
                "the texture's",
                "glTF /meshes/0/primitives/0/attributes: the primitive has no TEXCOORD_0, so its "
                "material's base colour texture cannot be mapped onto it"}));
}

TEST(GltfContent, SamplerEnumerationsAreChecked) {
  const Error e = load_fail(textured(png_image, json{}, {{"wrapS", 10}}).glb());
  EXPECT_EQ(e.code, ErrorCode::invalid_gltf);
  EXPECT_EQ(e.path, "/samplers/0/wrapS");
  EXPECT_EQ(e.message, "/samplers/0/wrapS: is 10, not one of 33071, 33648, 10497");
  GltfBuilder both = textured(png_image);
  both.doc["images"][0]["uri"] = "a.png";
  EXPECT_EQ(load_fail(both.glb()).path, "/images/0");
  GltfBuilder index = textured(png_image);
  index.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = 3;
  EXPECT_EQ(load_fail(index.glb()).path,
            "/materials/0/pbrMetallicRoughness/baseColorTexture/index");
}

// ---- light units ---------------------------------------------------------------------

/// A 10 x 10 grey plane at y = 0 (the ground of the Khronos light samples: baseColorFactor
/// 0.8, metallic 0, roughness 1), facing +y.
GltfBuilder ground() {
  GltfBuilder b;
  const int pos = b.add_vec3({-5, 0, -5, 5, 0, -5, 5, 0, 5, -5, 0, 5});
  const int nrm = b.add_vec3({0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0});
  const int idx = b.add_u16_indices({0, 2, 1, 0, 3, 2});
  const int mat = b.add_material(
      {{"name", "Ground"},
       {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.8, 0.8, 1}}, {"metallicFactor", 0}}}});
  b.add_node({{"name", "Plane"}, {"mesh", b.add_mesh(pos, nrm, idx, mat)}});
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  return b;
}

/// Rotated -90 degrees about x: the light's -z axis points down.
const json kDown = {std::sin(-std::numbers::pi / 4), 0, 0, std::cos(-std::numbers::pi / 4)};

/// Three coloured lights of 450 cd, each at `height` above a point 2 from the centre.
GltfBuilder three_lights(const std::string& type, double height, bool range) {
  GltfBuilder b = ground();
  const double r3 = std::sqrt(3.0);
  const double at[3][2] = {{2, 0}, {-1, -r3}, {-1, r3}};
  const char* names[3] = {"Red", "Green", "Blue"};
  std::vector<int> roots = {0};
  for (int i = 0; i < 3; ++i) {
    json colour = {0, 0, 0};
    colour[static_cast<std::size_t>(i)] = 1;
    json light = {{"name", names[i]}, {"type", type}, {"color", colour}, {"intensity", 450}};
    if (range) light["range"] = 10;
    if (type == "spot") light["spot"] = {{"innerConeAngle", 0.314}, {"outerConeAngle", 0.524}};
    const int l = b.add_light(light);
    roots.push_back(b.add_node({{"name", names[i]},
                                {"translation", {at[i][0], height, at[i][1]}},
                                {"rotation", kDown},
                                {"extensions", {{"KHR_lights_punctual", {{"light", l}}}}}}));
  }
  b.add_scene(roots);
  return b;
}

TEST(GltfContent, LightsAreExposedForTheBrightestOnTheAssetsBounds) {
  // Point lights 1 above the ground: 450 lux where each stands, so 450 lux is the unit.
  const GltfScene p = load_ok(three_lights("point", 1.0, true).glb());
  EXPECT_EQ(p.reference_lux, 450.0);
  ASSERT_EQ(p.lights.size(), 3u);
  for (const GltfLight& l : p.lights) {
    EXPECT_EQ(l.light_data.attenuation, glm::dvec3(0, 0, 1)) << l.name;  // att = 1 / d^2
    EXPECT_EQ(l.light_data.ambient, glm::dvec3(0));
  }
  EXPECT_EQ(p.lights[1].light_data.diffuse, glm::dvec3(0, 1, 0));
  EXPECT_EQ(p.warnings,
            (std::vector<std::string>{
                "glTF /extensions/KHR_lights_punctual/lights/0/range, "
                "/extensions/KHR_lights_punctual/lights/1/range and "
                "/extensions/KHR_lights_punctual/lights/2/range: the range is not applied: the "
                "light falls off with the inverse square of the distance at every distance"}));

  // Spot lights 5 above: 18 lux, and att = (450 / 18) / d^2 = 1 at 5.
  const GltfScene s = load_ok(three_lights("spot", 5.0, false).glb());
  EXPECT_EQ(s.reference_lux, 18.0);
  EXPECT_EQ(s.lights[0].light_data.attenuation, glm::dvec3(0, 0, 18.0 / 450.0));
  EXPECT_TRUE(s.warnings.empty());

  // A sun of 20000 lux is the unit; a lamp beside it is exposed for the sun.
  GltfBuilder d = ground();
  const int sun = d.add_light({{"type", "directional"}, {"intensity", 20000}});
  const int lamp = d.add_light({{"type", "point"}, {"intensity", 450}});
  d.add_node({{"name", "Sun"},
              {"rotation", kDown},
              {"extensions", {{"KHR_lights_punctual", {{"light", sun}}}}}});
  d.add_node({{"name", "Lamp"},
              {"translation", {0, 1, 0}},
              {"extensions", {{"KHR_lights_punctual", {{"light", lamp}}}}}});
  d.add_scene({0, 1, 2});
  const GltfScene m = load_ok(d.glb());
  EXPECT_EQ(m.reference_lux, 20000.0);
  EXPECT_EQ(m.lights[0].light_data.diffuse, glm::dvec3(1.0));
  const glm::dvec4 from = m.lights[0].light_data.position;
  EXPECT_NEAR(from.x, 0.0, 1e-12);
  EXPECT_NEAR(from.y, 1.0, 1e-12);
  EXPECT_NEAR(from.z, 0.0, 1e-12);
  EXPECT_EQ(from.w, 0.0);
  EXPECT_EQ(m.lights[1].light_data.attenuation, glm::dvec3(0, 0, 20000.0 / 450.0));
}

TEST(GltfContent, ReferenceDistanceInsideTheBoundsIsToTheNearestFace) {
  // Inside a 10 x 6 x 10 box, 2 below its top: 2 (more than 1/20 of the diagonal, 0.77).
  GltfBuilder b = ground();
  const int roof = b.add_node({{"mesh", 0}, {"translation", {0, 6, 0}}});
  const int l = b.add_light({{"type", "point"}, {"intensity", 10}});
  const int lamp = b.add_node(
      {{"translation", {1, 4, 1}}, {"extensions", {{"KHR_lights_punctual", {{"light", l}}}}}});
  b.add_scene({0, roof, lamp});
  EXPECT_DOUBLE_EQ(load_ok(b.glb()).reference_lux, 10 / 4.0);
  // On the surface: the floor of 1/20 of the diagonal, sqrt(10^2 + 6^2 + 10^2) / 20.
  b.doc["nodes"][static_cast<std::size_t>(lamp)]["translation"] = {1, 6, 1};
  EXPECT_DOUBLE_EQ(load_ok(b.glb()).reference_lux, 10 / (236.0 / 400.0));
  // No geometry: 1 unit.
  GltfBuilder only;
  const int k = only.add_light({{"type", "point"}, {"intensity", 7}});
  only.add_node({{"extensions", {{"KHR_lights_punctual", {{"light", k}}}}}});
  EXPECT_EQ(load_ok(only.glb()).reference_lux, 7.0);
  // Dark lights leave the unit at 0 and give no light.
  GltfBuilder dark = ground();
  const int z = dark.add_light({{"type", "point"}, {"intensity", 0}});
  dark.add_node(
      {{"translation", {0, 1, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", z}}}}}});
  dark.add_scene({0, 1});
  const GltfScene zs = load_ok(dark.glb());
  EXPECT_EQ(zs.reference_lux, 0.0);
  EXPECT_EQ(zs.lights.at(0).light_data.diffuse, glm::dvec3(0.0));
}

/// The asset as a scene: its objects, materials and lights, seen straight down from above by
/// an orthographic camera over the 10 x 10 ground, 65 x 65 pixels (pixel (32, 32) sees the
/// point under `centre`).
Scene top_view(const GltfScene& g, const glm::dvec3& centre) {
  Scene s;
  s.width = s.height = 65;
  s.camera.projection = Projection::orthographic;
  s.camera.eye = centre + glm::dvec3(0, 20, 0);
  s.camera.target = centre;
  s.camera.up = glm::dvec3(0, 0, -1);
  s.camera.ortho_height = 10.0;
  s.camera.far = 50.0;
  s.materials = g.materials;
  for (const GltfObject& o : g.objects) {
    Object obj;
    obj.name = o.name;
    obj.mesh = o.mesh_data;
    obj.model = o.model;
    obj.material = o.material;
    s.objects.push_back(obj);
  }
  for (const GltfLight& l : g.lights) s.lights.push_back(l.light_data);
  return s;
}

/// The lecture model (docs/MODEL.md) at a point of the ground (N = V = +y, ka * La = 0),
/// written out for the ground material: kd 0.8, ks 0.04, shininess 1.
glm::dvec3 ground_colour(const glm::dvec3& p, const std::vector<Light>& lights) {
  glm::dvec3 sum(0.0);
  const glm::dvec3 n(0, 1, 0);
  for (const Light& l : lights) {
    const glm::dvec3 to = glm::dvec3(l.position) - p;
    const double d = glm::length(to);
    const glm::dvec3 dir = to / d;
    const double att = 1.0 / (l.attenuation.x + l.attenuation.y * d + l.attenuation.z * d * d);
    double spot = 1.0;
    if (l.spot) {
      const double cos_phi = glm::dot(-dir, glm::normalize(l.spot->direction));
      spot = cos_phi >= std::cos(glm::radians(l.spot->cutoff_deg))
                 ? std::pow(std::max(cos_phi, 0.0), l.spot->exponent)
                 : 0.0;
    }
    const double nl = glm::dot(n, dir);
    const double k = std::max(glm::dot(n, glm::normalize(dir + n)), 0.0);
    sum +=
        spot * att *
        (0.8 * l.diffuse * std::max(nl, 0.0) + (nl > 0 ? 0.04 * l.specular * k : glm::dvec3(0.0)));
  }
  return sum;
}

void expect_exposed(const GltfScene& g, const char* what) {
  const glm::dvec3 under[3] = {{2, 0, 0}, {-1, 0, -std::sqrt(3.0)}, {-1, 0, std::sqrt(3.0)}};
  std::vector<Light> lights;
  for (const GltfLight& l : g.lights) lights.push_back(l.light_data);
  for (int i = 0; i < 3; ++i) {
    auto image = render_reference(top_view(g, under[i]), {1, 1});
    ASSERT_TRUE(image.ok()) << image.error().message;
    const double* px = image->pixel(32, 32);
    const glm::dvec3 expected = ground_colour(under[i], lights);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(px[c], expected[c], 1e-9) << what << " light " << i;
    // Under each light its own colour: 0.8 * 1 + 0.04 * 1 (N = L = H), the unit light.
    EXPECT_NEAR(px[i], 0.84, 0.01) << what << " light " << i;
    EXPECT_EQ(quantize(px[i]), 214) << what;
  }
  // Neither black nor saturated anywhere on the view of the whole ground.
  auto whole = render_reference(top_view(g, glm::dvec3(0.0)), {1, 1});
  ASSERT_TRUE(whole.ok());
  const Image im = quantize(whole.value());
  int saturated = 0, lit = 0;
  for (std::size_t k = 0; k < im.rgba.size(); k += 4) {
    const int top = std::max({im.rgba[k], im.rgba[k + 1], im.rgba[k + 2]});
    saturated += top == 255;
    lit += top >= 8;
  }
  EXPECT_EQ(saturated, 0) << what;
  EXPECT_GT(lit, 65 * 65 / 10) << what;
}

TEST(GltfContent, PhysicalLightSamplesRenderNeitherBlackNorSaturated) {
  expect_exposed(load_ok(three_lights("point", 1.0, true).glb()), "point");
  expect_exposed(load_ok(three_lights("spot", 5.0, false).glb()), "spot");

  // A sun of 20000 lux, 60 degrees above the horizon: 0.8 * sin 60 + 0.04 * k everywhere.
  GltfBuilder d = ground();
  const int sun = d.add_light({{"type", "directional"}, {"intensity", 20000}});
  const double a = -std::numbers::pi / 3;  // about x: -z turns to (0, -sin 60, -cos 60)
  d.add_node({{"rotation", {std::sin(a / 2), 0, 0, std::cos(a / 2)}},
              {"extensions", {{"KHR_lights_punctual", {{"light", sun}}}}}});
  d.add_scene({0, 1});
  const GltfScene g = load_ok(d.glb());
  auto image = render_reference(top_view(g, glm::dvec3(0.0)), {1, 1});
  ASSERT_TRUE(image.ok());
  const glm::dvec3 l =
      glm::normalize(glm::dvec3(0, std::sin(std::numbers::pi / 3), std::cos(std::numbers::pi / 3)));
  const double k = glm::dot(glm::dvec3(0, 1, 0), glm::normalize(l + glm::dvec3(0, 1, 0)));
  const double expected = 0.8 * l.y + 0.04 * k;
  EXPECT_NEAR(image->pixel(32, 32)[0], expected, 1e-9);
  EXPECT_NEAR(image->pixel(32, 32)[1], expected, 1e-9);
  EXPECT_GT(expected, 0.7);
  EXPECT_LT(expected, 0.8);
}

}  // namespace
}  // namespace shadepipe
