// The PrairieLearn results file (server/grading/grade_prairielearn.cpp) never reaches
// PrairieLearn's 1 MB: with more scenes than fit, the images of the last tests are
// dropped, one test at a time, and the top-level message says how many. The images here
// are noise, which no palette or deflate makes small.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <shadepipe/png.hpp>

#include "grading/grade_formats.hpp"

namespace shadepipe::server {
namespace {

namespace fs = std::filesystem;

std::string noise_png(std::uint32_t seed) {
  Image image{160, 160, std::vector<std::uint8_t>(160 * 160 * 4)};
  for (std::size_t i = 0; i < image.rgba.size(); ++i) {
    seed = seed * 1664525u + 1013904223u;
    image.rgba[i] = i % 4 == 3 ? 255 : static_cast<std::uint8_t>(seed >> 24);
  }
  const auto png = encode_png(image);
  EXPECT_TRUE(png);
  return std::string(png.value().begin(), png.value().end());
}

std::string read(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(PrairieLearnFormat, ImagesOfTheLastTestsAreDroppedToStayUnder1MB) {
  constexpr std::size_t kScenes = 12;  // about 104 KB of images each: 9 fit
  Assignment a;
  a.title = "many scenes";
  a.programs["p"] = {"p.vert", "p.frag", nullptr, nullptr};
  GradeResults results;
  results.assignment = &a;
  results.single = true;
  StudentResult st{{"alice", fs::path(testing::TempDir())}, {}, nlohmann::ordered_json::array()};
  for (std::size_t k = 0; k < kScenes; ++k) {
    GradedScene scene;
    scene.name = "scene" + std::to_string(k);
    scene.program = "p";
    a.scenes.push_back(scene);
    SceneOutcome o;
    o.verdict = "fail";
    o.metrics = {{"max_levels", 255}, {"fail_pixels", 1}, {"fail_percent", 50.0}};
    o.images = {noise_png(3 * k + 1), noise_png(3 * k + 2), noise_png(3 * k + 3)};
    st.scenes.push_back(std::move(o));
  }
  const fs::path file = fs::path(testing::TempDir()) / "prairielearn_many_scenes.json";
  const Status s = write_prairielearn(results, st, file);
  ASSERT_TRUE(s) << s.error().message;
  const std::string text = read(file);
  EXPECT_LT(text.size(), 1'000'000u);
  const auto doc = nlohmann::json::parse(text);
  ASSERT_EQ(doc["tests"].size(), kScenes);
  std::size_t with_images = 0;
  while (with_images < kScenes && doc["tests"][with_images].contains("images")) ++with_images;
  for (std::size_t k = with_images; k < kScenes; ++k)
    EXPECT_FALSE(doc["tests"][k].contains("images")) << k;  // dropped from the end only
  ASSERT_GT(with_images, 0u);
  ASSERT_LT(with_images, kScenes);
  EXPECT_EQ(doc["tests"][0]["images"].size(), 3u);
  EXPECT_EQ(doc["message"],
            "many scenes: 0/" + std::to_string(kScenes) + " points (the images of the last " +
                std::to_string(kScenes - with_images) + " of " + std::to_string(kScenes) +
                " scenes are left out: PrairieLearn takes results files under 1 MB)");
  fs::remove(file);
}

}  // namespace
}  // namespace shadepipe::server
