// The near misses of the "did you mean" hints (program/name_distance.hpp): the edit
// distance with swaps, the folding of case and underscores, and the length rule.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "program/interface_names.hpp"
#include "program/name_distance.hpp"

namespace shadepipe::detail {
namespace {

TEST(NameDistance, EditsAndSwaps) {
  EXPECT_EQ(edit_distance("", ""), 0u);
  EXPECT_EQ(edit_distance("abc", ""), 3u);
  EXPECT_EQ(edit_distance("", "ab"), 2u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("uview", "uveiw"), 1u);  // one swap of neighbours
  EXPECT_EQ(edit_distance("ca", "abc"), 3u);       // no character edited twice
  EXPECT_EQ(edit_distance("shininess", "shinines"), 1u);
}

TEST(NameDistance, Folding) {
  EXPECT_EQ(folded_name("uRotate"), "urotate");
  EXPECT_EQ(folded_name("light_Pos"), "lightpos");
}

TEST(NameDistance, NearMisses) {
  EXPECT_TRUE(near_miss("uRotate", "urotate"));         // case
  EXPECT_TRUE(near_miss("u_translate", "utranslate"));  // underscores
  EXPECT_TRUE(near_miss("light_pos", "lightPos"));
  EXPECT_TRUE(near_miss("uscal", "uscale"));                       // 5 characters: one edit
  EXPECT_FALSE(near_miss("uscl", "uscale"));                       // two edits on a short name
  EXPECT_TRUE(near_miss("materail_diffuse", "material_diffuse"));  // a swap
  EXPECT_TRUE(near_miss("ModelVeiwMatrx", "modelViewMatrix"));     // a swap and an insert
  EXPECT_FALSE(near_miss("uTime", "uView"));
  EXPECT_FALSE(near_miss("uView", "uView"));  // the same name is no miss
  EXPECT_FALSE(near_miss("uv", "uw"));        // short names only when equal once folded
  EXPECT_TRUE(near_miss("UV", "uv"));
  EXPECT_FALSE(near_miss("uColor", "uColour2x"));
}

TEST(NameDistance, NearestOfTheInterfaceNames) {
  const auto names = interface_uniform_names();
  EXPECT_EQ(nearest_miss("uRotate", names), "urotate");
  EXPECT_EQ(nearest_miss("uTranslate", names), "utranslate");
  EXPECT_EQ(nearest_miss("modelview", names), "ModelView");
  EXPECT_EQ(nearest_miss("Light_Position", names), "light_position");
  EXPECT_EQ(nearest_miss(without_indices("uLight[2].diffuse"), names), "uLights[].diffuse");
  EXPECT_EQ(with_indices("uLights[].diffuse", "uLight[2].diffuse"), "uLights[2].diffuse");
  EXPECT_FALSE(nearest_miss("uTime", names));
  const std::vector<std::string> declared = {"uColor", "uColors"};
  EXPECT_EQ(nearest_miss("uColour", declared), "uColor");  // the fewest edits
}

}  // namespace
}  // namespace shadepipe::detail
