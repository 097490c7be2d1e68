// Writes the seed corpora of the fuzz targets: `fuzz_make_seeds OUT_DIR SOURCE_DIR` fills
// OUT_DIR/{framing,request,gltf,png,compare,images}/ (scripts/fuzz.sh runs it into the build
// directory, so no corpus is committed). The seeds are the repository's own inputs: the
// requests of examples/ and the canonical scenes (bench/scenes/), the student shaders of
// examples/grading, the regression vectors of tests/{render,server}/unit/*_test.cpp and
// tests/protocol/*.py (rebuilt here, since they are code there), framed transcripts of the
// protocol, glTF assets built with tests/gltf_builder.hpp (sound ones, and each hostile
// vector of gltf_test.cpp), PNGs of our own encoder, and EXR and TIFF files written through
// the OpenImageIO module (whole, truncated, and with a huge declared size) when it is built.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/image.hpp>
#include <shadepipe/image_codec.hpp>
#include <shadepipe/png.hpp>

#include "fuzz_support.hpp"
#include "gltf_builder.hpp"
#include "protocol/framing.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using shadepipe::testing::bytes_of;
using shadepipe::testing::GltfBuilder;
using Bytes = std::vector<std::uint8_t>;

fs::path g_out;
int g_count = 0;

void seed(const std::string& corpus, const std::string& name, const std::string& bytes) {
  const fs::path path = g_out / corpus / name;
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ++g_count;
}

void seed(const std::string& corpus, const std::string& name, const Bytes& bytes) {
  seed(corpus, name, std::string(bytes.begin(), bytes.end()));
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string line(const json& j) {
  return j.dump() + "\n";
}

// ---- glTF ----------------------------------------------------------------------------

GltfBuilder external_buffer(const std::string& uri) {
  GltfBuilder b = shadepipe::fuzz::cube_asset();
  json d = b.doc;
  d["buffers"] = json::array({{{"byteLength", b.bin.size()}, {"uri", uri}}});
  GltfBuilder out;
  out.doc = d;
  return out;
}

/// Sound assets and every hostile vector of tests/render/unit/gltf_test.cpp, by name.
std::vector<std::pair<std::string, Bytes>> gltf_assets() {
  std::vector<std::pair<std::string, Bytes>> out;
  const auto add = [&](const std::string& name, Bytes bytes) {
    out.emplace_back(name, std::move(bytes));
  };
  const GltfBuilder cube = shadepipe::fuzz::cube_asset();
  add("cube.glb", cube.glb());
  add("cube_data_uri.gltf", bytes_of(cube.gltf()));

  // Hierarchy, TRS and matrices, lights, cameras, a sparse accessor (RandomFieldValues).
  GltfBuilder rich = cube;
  rich.add_node({{"name", "Child"},
                 {"mesh", 0},
                 {"translation", {1, 2, 3}},
                 {"rotation", {0, 0.7071068, 0, 0.7071068}},
                 {"scale", {2, 2, 2}},
                 {"camera", 0},
                 {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  rich.add_node({{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 4, 5, 6, 1}}, {"mesh", 0}});
  rich.doc["nodes"][0]["children"] = {1, 2};
  rich.add_camera({{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}});
  rich.add_camera({{"type", "orthographic"},
                   {"orthographic", {{"xmag", 1}, {"ymag", 1}, {"znear", 0.1}, {"zfar", 10}}}});
  rich.add_light({{"type", "spot"}, {"spot", {{"outerConeAngle", 0.5}}}, {"intensity", 3}});
  rich.add_light({{"type", "directional"}, {"color", {1, 0.5, 0.25}}});
  rich.add_light({{"type", "point"}, {"range", 10}});
  const std::vector<std::uint16_t> which = {5};
  const std::vector<float> values = {1, 2, 3};
  const int iv = rich.add_view(which.data(), 2);
  const int vv = rich.add_view(values.data(), 12);
  rich.doc["accessors"][0]["sparse"] = {{"count", 1},
                                        {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                        {"values", {{"bufferView", vv}}}};
  rich.add_material({{"name", "Shiny"},
                     {"pbrMetallicRoughness", {{"metallicFactor", 1.0}, {"roughnessFactor", 0.1}}},
                     {"emissiveFactor", {0.1, 0.1, 0.1}},
                     {"alphaMode", "BLEND"}});
  rich.add_scene({0}, "main");
  rich.doc["scene"] = 1;
  add("rich.glb", rich.glb());
  add("rich.gltf", bytes_of(rich.gltf()));

  // Strips, fans, unindexed, u8 and u32 indices, normalized shorts, interleaved.
  GltfBuilder modes;
  const int pos = modes.add_vec3({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0});
  const int u8 = [&] {
    const std::vector<std::uint8_t> idx = {0, 1, 2, 3};
    return modes.add_array(idx, 5121, "SCALAR", 1);
  }();
  const int u32 = modes.add_u32_indices({0, 1, 2, 2, 1, 3});
  const std::vector<std::int16_t> shorts = {0, 0, 0, 32767, 0, 0, 0, 32767, 0};
  const int norm = modes.add_array(shorts, 5122, "VEC3", 3, true);
  modes.add_node({{"mesh", modes.add_mesh(pos, -1, u8, -1, 5)}});  // strip
  modes.add_node({{"mesh", modes.add_mesh(pos, -1, u8, -1, 6)}});  // fan
  modes.add_node({{"mesh", modes.add_mesh(pos, -1, u32)}});        // u32 list
  modes.add_node({{"mesh", modes.add_mesh(norm)}});                // unindexed, normalized
  modes.add_node({{"mesh", modes.add_mesh(pos, -1, -1, -1, 0)}});  // points
  modes.add_node({{"mesh", modes.add_mesh(pos, -1, u8, -1, 1)}});  // lines
  modes.add_node({{"mesh", modes.add_mesh(pos, -1, -1, -1, 2)}});  // line loop
  modes.add_node({{"mesh", modes.add_mesh(pos, -1, u8, -1, 3)}});  // line strip
  const std::vector<float> inter = {0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1};
  const int view = modes.add_view(inter.data(), inter.size() * 4, 24);
  const int ip = modes.add_accessor(view, 5126, 3, "VEC3");
  const int in = modes.add_accessor(view, 5126, 3, "VEC3", 12);
  modes.add_node({{"mesh", modes.add_mesh(ip, in)}});
  add("modes.glb", modes.glb());

  // File references beneath the asset root (fuzz_support.hpp) and out of it.
  for (const char* uri :
       {"cube.bin", "./cube.bin", "alias.bin", "models/cube.bin", "empty.bin", "out.bin",
        "outdir/secret.bin", "sub", "fifo", "missing.bin", "../outside/secret.bin",
        "%2e%2e/outside/secret.bin", "/etc/hostname", "file:///etc/hostname",
        "http://example.invalid/a.bin", ".", "a.bin%00.png", "data:;base64,AAAA"})
    add(std::string("uri_") + std::to_string(out.size()) + ".gltf",
        bytes_of(external_buffer(uri).doc.dump()));

  // Vertex colours, texture coordinates and a base colour texture: a PNG in a bufferView,
  // a sampler, KHR_texture_transform; and the sections that are only warned about.
  GltfBuilder textured = cube;
  shadepipe::Image texels;
  texels.width = texels.height = 2;
  texels.rgba = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128};
  const auto png = shadepipe::encode_png(texels);
  const std::vector<float> uv(48, 0.5f);
  const std::vector<std::uint8_t> rgba(96, 200);
  const int texcoords = textured.add_array(uv, 5126, "VEC2", 2);
  const int colours = textured.add_array(rgba, 5121, "VEC4", 4, true);
  textured.doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = texcoords;
  textured.doc["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = colours;
  const int sampler = textured.add_sampler(
      {{"magFilter", 9728}, {"minFilter", 9987}, {"wrapS", 33071}, {"wrapT", 33648}});
  const int image = textured.add_image(png.value(), "image/png");
  textured.add_texture({{"source", image}, {"sampler", sampler}});
  textured.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {
      {"index", 0},
      {"extensions",
       {{"KHR_texture_transform", {{"offset", {0.5, 0}}, {"rotation", 1}, {"scale", {2, 2}}}}}}};
  textured.doc["materials"][0]["normalTexture"] = {{"index", 0}};
  textured.doc["animations"] = json::array({{{"channels", json::array()}}});
  textured.doc["extensionsUsed"] = {"KHR_texture_transform", "KHR_materials_clearcoat"};
  add("textured.glb", textured.glb());
  add("textured.gltf", bytes_of(textured.gltf()));

  // Images that materials use are read by the asset rules (these two are refused); an
  // image bufferView past its buffer.
  GltfBuilder images = cube;
  images.doc["images"] = json::array({{{"uri", "."}}, {{"uri", "../../etc/hostname"}}});
  images.doc["textures"] = json::array({{{"source", 0}}});
  images.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  add("images.glb", images.glb());
  GltfBuilder image_view = cube;
  image_view.doc["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", 1000000000}, {"byteLength", 16}});
  image_view.doc["images"] = json::array({{{"bufferView", 3}, {"mimeType", "image/png"}}});
  add("image_view.glb", image_view.glb());

  // Deep extras (kept short here: the depth check is what matters).
  add("deep_extras.gltf", bytes_of("{\"asset\": {\"version\": \"2.0\", \"extras\": " +
                                   std::string(100, '[') + std::string(100, ']') + "}}"));

  // Accessor ranges, types and sparse ranges.
  const auto accessor = [&](const std::string& name, auto edit) {
    GltfBuilder b = cube;
    b.doc["accessors"].push_back(b.doc["accessors"][0]);
    b.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 3;
    edit(b.doc["accessors"][3], b.doc);
    add(name, b.glb());
  };
  accessor("acc_offset4.glb", [](json& a, json&) { a["byteOffset"] = 4; });
  accessor("acc_offset1000.glb", [](json& a, json&) { a["byteOffset"] = 1000; });
  accessor("acc_count25.glb", [](json& a, json&) { a["count"] = 25; });
  accessor("acc_count_huge.glb", [](json& a, json&) { a["count"] = 9007199254740991ull; });
  accessor("acc_offset_float.glb", [](json& a, json&) { a["byteOffset"] = 4.0; });
  accessor("acc_view_2e32.glb", [](json& a, json&) { a["bufferView"] = 4294967296ull; });
  accessor("acc_component.glb", [](json& a, json&) { a["componentType"] = 5130; });
  accessor("acc_type.glb", [](json& a, json&) { a["type"] = "VEC2"; });
  accessor("view_length.glb", [](json&, json& d) { d["bufferViews"][0]["byteLength"] = 1000; });
  accessor("view_stride.glb", [](json&, json& d) { d["bufferViews"][0]["byteStride"] = 8; });
  accessor("view_buffer.glb", [](json&, json& d) { d["bufferViews"][0]["buffer"] = 1; });
  const auto sparse = [&](const std::string& name, json s) {
    accessor(name, [s](json& a, json&) { a["sparse"] = s; });
  };
  sparse("sparse_idx_off.glb",
         {{"count", 1},
          {"indices", {{"bufferView", 2}, {"byteOffset", 100}, {"componentType", 5123}}},
          {"values", {{"bufferView", 0}}}});
  sparse("sparse_val_off.glb", {{"count", 24},
                                {"indices", {{"bufferView", 2}, {"componentType", 5123}}},
                                {"values", {{"bufferView", 0}, {"byteOffset", 280}}}});
  sparse("sparse_order.glb", {{"count", 4},
                              {"indices", {{"bufferView", 2}, {"componentType", 5123}}},
                              {"values", {{"bufferView", 0}}}});
  sparse("sparse_count.glb", {{"count", 30},
                              {"indices", {{"bufferView", 2}, {"componentType", 5123}}},
                              {"values", {{"bufferView", 0}}}});

  // Index values past the vertices; a NaN position.
  GltfBuilder past;
  const int pp = past.add_vec3({0, 0, 0, 1, 0, 0, 0, 1, 0});
  past.add_node({{"mesh", past.add_mesh(pp, -1, past.add_u16_indices({0, 1, 3}))}});
  add("index_past.glb", past.glb());
  GltfBuilder nan;
  nan.add_node({{"mesh", nan.add_mesh(nan.add_vec3({0, 0, 0, 1, 0, 0, 0, NAN, 0}))}});
  add("nan_position.glb", nan.glb());

  // Nodes that do not form trees: a cycle, a node with two parents.
  GltfBuilder cycle = cube;
  cycle.doc["nodes"][0]["children"] = {0};
  add("node_cycle.glb", cycle.glb());
  GltfBuilder shared_child = cube;
  shared_child.add_node({{"children", {0}}});
  shared_child.add_node({{"children", {0}}});
  shared_child.doc["scenes"][0]["nodes"] = {1, 2};
  add("node_two_parents.glb", shared_child.glb());

  // Malformed GLB containers and documents.
  Bytes truncated = cube.glb();
  truncated.resize(truncated.size() - 8);
  add("glb_truncated.glb", truncated);
  Bytes long_bin = cube.glb();
  const std::size_t json_length = long_bin[12] | long_bin[13] << 8;
  long_bin[20 + json_length] = static_cast<std::uint8_t>(long_bin[20 + json_length] + 8);
  add("glb_long_bin.glb", long_bin);
  Bytes version = cube.glb();
  version[4] = 1;
  add("glb_version1.glb", version);
  add("glb_magic_only.glb", Bytes{'g', 'l', 'T', 'F'});
  add("text_cut.gltf", bytes_of("{\"asset\": "));
  add("text_array.gltf", bytes_of("[]"));
  add("text_empty_object.gltf", bytes_of("{}"));
  add("text_version1.gltf", bytes_of(R"({"asset": {"version": "1.0"}})"));
  add("text_draco.gltf", bytes_of(R"({"asset": {"version": "2.0"},
                                      "extensionsRequired": ["KHR_draco_mesh_compression"]})"));
  return out;
}

// ---- requests ------------------------------------------------------------------------

/// Request seeds: header line, then the blobs its "blobs" declares.
void request_seeds(const fs::path& source) {
  int n = 0;
  const auto add = [&](const std::string& header, const std::string& blobs = {}) {
    seed("request", "r" + std::to_string(n++), header + "\n" + blobs);
  };
  // examples/ and the canonical scenes of bench/scenes/, each as one line.
  std::vector<fs::path> files;
  for (const fs::path& dir : {source / "examples", source / "bench" / "scenes"}) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    const json j = json::parse(read_text(f), nullptr, false);
    if (j.is_object() && !j.contains("programs")) add(j.dump());
  }
  // Student shaders of examples/grading as custom shaders, and a compare of two of them.
  const fs::path subs = source / "examples" / "grading" / "submissions";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(subs, ec)) {
    for (const char* program : {"phong", "gouraud"}) {
      const fs::path vert = entry.path() / (std::string(program) + ".vert");
      const fs::path frag = entry.path() / (std::string(program) + ".frag");
      if (!fs::exists(vert) || !fs::exists(frag)) continue;
      const json shaders = {{"vertex", read_text(vert)}, {"fragment", read_text(frag)}};
      add(json{{"width", 32}, {"height", 32}, {"shaders", shaders}}.dump());
      add(json{{"op", "compare"},
               {"width", 16},
               {"height", 16},
               {"shaders", shaders},
               {"tolerance", {{"fail", 0.02}, {"fail_percent", 0.1}, {"shift_tolerance", 1}}},
               {"heatmap", true}}
              .dump());
    }
  }
  // The regression vectors of tests/protocol/test_transcripts.py and the unit tests.
  for (
      const char* text : {
          R"({})",
          R"({"op": "info", "id": 7})",
          R"({"id": "u", "op": "render", "shineness": 3})",
          R"({"materials": {"red": {"shineness": 8}}})",
          R"({"id": "t", "width": "wide"})",
          R"({"id": "d", "width": 8, "width": 9})",
          R"({"id": "op", "op": "dance"})",
          R"({"id": "w", "width": 100000})",
          R"({"id": "m", "msaa": 32})",
          R"({"id": "n", "global_ambient": [1e400, 0, 0]})",
          R"({"id": "neg", "blobs": [-1]})",
          R"({"id": 1e-400, "background": [0, 0, 0, 1]})",
          R"({"id": 18446744073709551616, "width": 8})",
          "\xEF\xBB\xBF{\"width\": 8}",
          R"({"id": "x", "pad": "\ud800"})",
          R"({"lights": [{"position": [0, 0, 0, 0]}]})",
          R"({"lights": [{"position": [1, 1, 1, 1], "attenuation": [0, 0, 0]}]})",
          R"({"lights": [{"position": [0, 0, -1, 1], "space": "view", "attenuation": [1, 0, 0]},
                          {"position": [1, 1, 1, 1], "space": "object:ball",
                           "spot": {"direction": [0, -1, 0], "cutoff_deg": 30, "exponent": 2}}]})",
          R"({"camera": {"eye": [0, 0, 3], "target": [0, 0, 3]}})",
          R"({"camera": {"projection": "orthographic", "ortho_height": 2, "up": [0, 0, 1]}})",
          R"({"objects": [{"mesh": {"primitive": "sphere", "slices": 1048577, "stacks": 2}}]})",
          R"({"objects": [{"mesh": {"primitive": "torus", "slices": 3, "stacks": 3}},
                           {"mesh": {"primitive": "plane", "subdivisions": 4}},
                           {"mesh": {"primitive": "cube", "size": 0}},
                           {"mesh": {"primitive": "sphere", "exact": true}}]})",
          R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                     "indices": [0, 1, 3]}}]})",
          R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                     "normals": [0, 0, 0, 0, 0, 0, 0, 0, 0]}}]})",
          R"({"objects": [{"name": "a", "transform": {"scale": [0, 0, 0],
                            "rotate": {"axis": [0, 0, 0], "deg": 90}}}, {"name": "a"}]})",
          R"({"objects": [{"transform": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1e308]}}]})",
          R"({"materials": {"a/b~c": {"diffuse": [1, 1, 1, 2]}}, "objects": [{"material": "a/b~c"}]})",
          R"({"output": {"encoding": "base64", "compression": 12, "filter": "paeth"}})",
          R"({"backend": "reference", "width": 8, "height": 8, "polygon_mode": "line"})",
          R"({"op": "compare", "reference": {"shading": "gouraud"}, "tolerance": {"fail": -1}})",
          R"({"shaders": {"vertex": "  \n", "fragment": 3}})",
          R"({"objects": [{"mesh": {"gltf": {"file": "cube.glb"}}}]})",
          R"({"objects": [{"mesh": {"gltf": {"file": "models/cube.gltf"}, "scene": 0}}]})",
          R"({"objects": [{"mesh": {"gltf": {"file": "../outside/secret.bin"}}}]})",
          R"({"objects": [{"mesh": {"gltf": {"file": "out.bin"}}}]})",
          R"({"objects": [{"mesh": {"gltf": {"file": "fifo"}}}]})",
          R"({"objects": [{"mesh": {"gltf": {"blob": 0, "file": "cube.glb"}}}]})",
          R"({"objects": [{"mesh": {"gltf": {"blob": 3}}}], "blobs": [1]})",
          R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0],
                                     "topology": "line_loop", "colors": [1, 0, 0, 0, 1, 0,
                                     0, 0, 1, 1, 1, 1]}},
                           {"mesh": {"positions": [0, 0, 0, 1, 0, 0], "topology": "lines",
                                     "indices": [1, 0]}},
                           {"mesh": {"positions": [0, 0, 0, 1, 1, 1], "topology": "points",
                                     "colors": [1, 0, 0, 0.5, 0, 1, 0, 1]}},
                           {"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                     "topology": "line_strip", "indices": [0, 1, 2, 0]}}]})",
          R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                     "topology": "lines"}}]})",
          R"({"exposure": 2.5, "camera": {"fit": true, "eye": [1, 2, 3]}})",
          R"({"camera": {"fit": true, "projection": "orthographic", "near": 1}})",
          R"({"textures": {"uTex": {"file": "img/tex.png", "wrap": "mirrored_repeat",
                                    "filter": "nearest", "mipmaps": false}},
              "materials": {"m": {"texture": "uTex", "texture_transform":
                                  {"offset": [0, 1], "rotation": 1.5708, "scale": [0.5, 0.5]}}},
              "objects": [{"material": "m", "mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                                                     "texcoords": [0, 0, 1, 0, 0, 1]}},
                          {"material": "m"}]})",
          R"({"textures": {"uTex": {"file": "../outside/secret.bin"},
                           "gl_x": {"file": "cube.bin"}}})",
          R"({"textures": {"t": {"file": "cube.bin"}}})",
          R"({"textures": {"t": {"blob": 0}}, "blobs": [4]})",
      })
    add(text);
  // A texture PNG as a blob, whole and cut short.
  const Bytes png = shadepipe::fuzz::texture_png();
  for (const std::size_t size : {png.size(), std::size_t{33}, png.size() - 5}) {
    const json header = {
        {"textures", {{"material.diffuse", {{"blob", 0}, {"wrap_s", "clamp_to_edge"}}}}},
        {"materials", {{"m", {{"texture", "material.diffuse"}}}}},
        {"objects", {{{"material", "m"}}}},
        {"blobs", {size}}};
    add(header.dump(), std::string(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(size)));
  }
  add(R"({"x": )" + std::string(100, '[') + std::string(100, ']') + "}");
  add(R"({"pad": ")" + std::string(5000, 'x') + "\"}");
  // glTF assets as blobs of a request.
  for (const char* asset : {"cube.glb", "rich.glb", "rich.gltf", "modes.glb", "uri_1.gltf"}) {
    for (const auto& [name, bytes] : gltf_assets()) {
      if (name != asset) continue;
      json header = {{"id", name},
                     {"objects",
                      {{{"name", "m"},
                        {"mesh", {{"gltf", {{"blob", 0}}}, {"lights", true}}},
                        {"transform", {{"translate", {0, 0, -1}}}}}}},
                     {"blobs", {bytes.size()}}};
      add(header.dump(), std::string(bytes.begin(), bytes.end()));
      header["camera"] = {{"gltf", 0}};
      add(header.dump(), std::string(bytes.begin(), bytes.end()));
    }
  }
}

// ---- framing -------------------------------------------------------------------------

void framing_seeds(const fs::path& source) {
  using shadepipe::server::frame_message;
  int n = 0;
  // Settings bytes (fuzz_framing.cpp): default limits, or small ones.
  const auto add = [&](const std::string& stream, std::uint8_t flags = 0, std::uint8_t header = 0,
                       std::uint8_t message = 0) {
    std::string s = {static_cast<char>(flags), static_cast<char>(header),
                     static_cast<char>(message)};
    seed("framing", "f" + std::to_string(n++), s + stream);
  };
  const std::string small = R"({"width": 8, "height": 8})";
  add(small + "\n");
  add(frame_message(R"({"id": 1, "blobs": [3, 0, 5]})",
                    std::vector<std::string>{"abc", "", "\n\n{}\n\n"}) +
      small + "\n");
  add(frame_message(R"({"id": 2, "blobs": [{"bytes": 4}, 2.0]})",
                    std::vector<std::string>{"\0\0\0\0", "xy"}));
  add("\n\r\n  \n" + small + "\r\n\n" + small + "\n");
  add(R"({"id": "short", "blobs": [100]})"
      "\n0123456789");
  add(small + "\n" + R"({"id": 2, "wid)");
  add(R"({"blobs": [18446744073709551615, 1]})"
      "\nabc" +
      small + "\n");
  add(R"({"blobs": [-1]})"
      "\n" +
      small + "\n");
  add("this is not json\n[1, 2, 3]\n{\"id\": \"\xff\xfe\"}\n" + small + "\n");
  add(std::string("   \t  ") + "\n   ");
  // Small limits: a header at, over and far over the limit, blobs past the message limit.
  add(std::string(16, 'x') + "\n" + std::string(17, 'y') + "\r\n" + small + "\n", 0x80, 15, 8);
  add(std::string(40, ' ') + "\n" + std::string(40, 'z') + small + "\n", 0x83, 30, 8);
  add(R"({"blobs": [40]})"
      "\n" +
          std::string(40, 'b') + small + "\n",
      0x85, 63, 4);
  add(R"({"blobs":[2]})"
      "\nab"
      R"({"blobs":[1]})",
      0xc1, 20, 2);
  // The examples, pipelined.
  std::string examples;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(source / "examples", ec)) {
    if (entry.path().extension() != ".json") continue;
    const json j = json::parse(read_text(entry.path()), nullptr, false);
    if (j.is_object()) examples += line(j);
  }
  add(examples, 0x07);
}

// ---- PNG and compare -----------------------------------------------------------------

void png_seeds() {
  int n = 0;
  const auto add = [&](std::uint8_t mode, const Bytes& rest) {
    Bytes s = {mode};
    s.insert(s.end(), rest.begin(), rest.end());
    seed("png", "p" + std::to_string(n++), s);
  };
  // Encode mode: FuzzedDataProvider reads the settings from the end of the input.
  for (int k = 0; k < 8; ++k) {
    Bytes rest;
    for (int i = 0; i < 64 + 37 * k; ++i) rest.push_back(static_cast<std::uint8_t>(i * (k + 1)));
    for (int i = 0; i < 8; ++i) rest.push_back(static_cast<std::uint8_t>(k * 31 + i * 7));
    add(0, rest);
  }
  // Encode mode at 256 x 256 with alpha, levels 1 to 3, parallel: the helper-thread path of
  // PngOptions::parallel; and the fast level (kPngFast) with the Up filter. FuzzedDataProvider
  // takes the settings from the end, last byte first: width, height, alpha, level (its byte
  // is the level - kPngFast), big, filter, allow_rgb, parallel, broken.
  for (int level : {1, 2, 3, shadepipe::kPngFast}) {
    Bytes rest;
    for (int i = 0; i < 997; ++i) rest.push_back(static_cast<std::uint8_t>(i * 7 + (i >> 5)));
    const auto filter = static_cast<std::uint8_t>(level == shadepipe::kPngFast ? 1 : level);
    const std::uint8_t settings[] = {
        255, 255, 1, static_cast<std::uint8_t>(level - shadepipe::kPngFast), 0, filter, 1, 1, 5};
    for (int i = static_cast<int>(std::size(settings)) - 1; i >= 0; --i)
      rest.push_back(settings[i]);
    add(0, rest);
  }
  // Decode mode: PNGs of our encoder, RGB and RGBA, every filter.
  for (int k = 0; k < 8; ++k) {
    shadepipe::Image image{3 + k, 2 + k, {}};
    image.rgba.resize(std::size_t(image.width) * image.height * 4);
    for (std::size_t i = 0; i < image.rgba.size(); ++i)
      image.rgba[i] = (k % 2 == 0 && i % 4 == 3) ? 255 : static_cast<std::uint8_t>(i * 13 + k);
    shadepipe::PngOptions o;
    o.filter = static_cast<shadepipe::PngFilter>(k % 4);
    o.compression = k == 7 ? shadepipe::kPngFast : k;
    auto png = shadepipe::encode_png(image, o);
    if (png) add(1, png.value());
  }
}

void compare_seeds() {
  for (int k = 0; k < 6; ++k) {
    std::string s;
    for (int i = 0; i < 48 + 40 * k; ++i) s.push_back(static_cast<char>((i * (k + 3)) ^ (i >> 3)));
    seed("compare", "c" + std::to_string(k), s);
  }
}

void image_seeds() {
  int n = 0;
  const auto add = [&](const Bytes& bytes) { seed("images", "i" + std::to_string(n++), bytes); };
  // A JPEG's start (SOI, an APP0 marker) and a PNG: the other signatures the decoder takes.
  add(Bytes{0xff, 0xd8, 0xff, 0xe0, 0x00, 0x10, 'J', 'F', 'I', 'F', 0x00, 0x01, 0x01});
  shadepipe::Image small{3, 2, Bytes(24, 200)};
  if (auto png = shadepipe::encode_png(small)) add(png.value());
  auto codec = shadepipe::ImageCodec::load(shadepipe::ImageFormat::exr);
  if (!codec) return;
  shadepipe::FloatImage f{5, 4, std::vector<double>(80)};
  for (std::size_t i = 0; i < f.rgba.size(); ++i) f.rgba[i] = 0.1 * double(i % 23) - 0.3;
  const std::vector<float> depth(20, 2.5f);
  const Bytes files[] = {
      codec.value()->encode(f, shadepipe::ImageFormat::exr).value(),
      codec.value()->encode(f, shadepipe::ImageFormat::exr, true, &depth).value(),
      codec.value()->encode(f, shadepipe::ImageFormat::tiff).value()};
  for (const Bytes& file : files) {
    add(file);
    add(Bytes(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(file.size() / 2)));
  }
  // TIFF (little-endian) whose IFD declares 2^20 x 2^20 pixels: refused before decoding.
  Bytes huge = files[2];
  for (std::size_t i = 8; i + 12 <= huge.size() && i < 256; i += 2)
    if (huge[i] == 0x00 && huge[i + 1] == 0x01 && huge[i + 2] == 0x04) {  // tag 256 LONG
      huge[i + 8] = 0x00;
      huge[i + 9] = 0x00;
      huge[i + 10] = 0x10;
      huge[i + 11] = 0x00;
    }
  add(huge);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT_DIR SOURCE_DIR\n", argv[0]);
    return 2;
  }
  g_out = argv[1];
  const fs::path source = argv[2];
  for (const auto& [name, bytes] : gltf_assets()) seed("gltf", name, bytes);
  request_seeds(source);
  framing_seeds(source);
  png_seeds();
  compare_seeds();
  image_seeds();
  std::printf("fuzz_make_seeds: %d seeds in %s\n", g_count, g_out.c_str());
  return 0;
}
