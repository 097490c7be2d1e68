// What the junit and html formats print of a student's bytes (grade_markup.hpp): valid
// UTF-8 kept, anything else (invalid or overlong sequences, surrogates, control
// characters, U+FFFE) one U+FFFD per bad byte or character, and the markup characters as
// references, in text and in attributes; and the assignment title as a classname part.
#include <gtest/gtest.h>

#include <string>

#include "grading/grade_markup.hpp"

namespace shadepipe::server {
namespace {

const std::string kBad = "\xEF\xBF\xBD";  // U+FFFD

TEST(GradeMarkup, EscapesTheMarkupCharacters) {
  EXPECT_EQ(markup_text("a&b<c>d\"e'f]]>"), "a&amp;b&lt;c&gt;d\"e'f]]&gt;");
  EXPECT_EQ(markup_attribute("a&b<c>d\"e'f"), "a&amp;b&lt;c&gt;d&quot;e'f");
}

TEST(GradeMarkup, KeepsTabsAndNewlinesInTextButNotInAttributes) {
  EXPECT_EQ(markup_text("a\tb\nc\rd"), "a\tb\nc&#13;d");
  EXPECT_EQ(markup_attribute("a\tb\nc\rd"), "a&#9;b&#10;c&#13;d");
}

TEST(GradeMarkup, ReplacesControlCharacters) {
  EXPECT_EQ(markup_text(std::string("a\0b", 3)), "a" + kBad + "b");
  EXPECT_EQ(markup_text("\x1b[31m"), kBad + "[31m");
  EXPECT_EQ(markup_text("\x7f"), kBad);
  EXPECT_EQ(markup_text("\xC2\x85"), kBad);      // U+0085, a C1 control
  EXPECT_EQ(markup_text("\xEF\xBF\xBE"), kBad);  // U+FFFE
}

TEST(GradeMarkup, KeepsValidUtf8AndReplacesInvalidBytes) {
  EXPECT_EQ(markup_text("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"),
            "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80");
  EXPECT_EQ(markup_text("a\xFF"
                        "b"),
            "a" + kBad + "b");
  EXPECT_EQ(markup_text("\xC0\xAF"), kBad + kBad);                        // overlong "/"
  EXPECT_EQ(markup_text("\xED\xA0\x80"), kBad + kBad + kBad);             // a surrogate
  EXPECT_EQ(markup_text("\xE2\x82"), kBad + kBad);                        // cut short
  EXPECT_EQ(markup_text("\xF4\x90\x80\x80"), kBad + kBad + kBad + kBad);  // over U+10FFFF
}

TEST(GradeMarkup, SlugsTheTitle) {
  EXPECT_EQ(slug("Phong and Gouraud shading (lecture exercise)"),
            "phong-and-gouraud-shading-lecture-exercise");
  EXPECT_EQ(slug("  CS 4731: A2!  "), "cs-4731-a2");
  EXPECT_EQ(slug("()"), "assignment");
}

TEST(GradeMarkup, SummarisesMetricsAndToleratesNulls) {
  const nlohmann::ordered_json m = {{"max_levels", 219},
                                    {"fail_percent", 5.07202148},
                                    {"warn_percent", 6.575},
                                    {"psnr", nullptr}};
  EXPECT_EQ(metrics_summary(m),
            "max 219/255, 5.07% of the pixels over the fail tolerance (6.58% over warn)");
  EXPECT_FALSE(metric(m, "psnr"));
  EXPECT_FALSE(metric(m, "rmse"));
  EXPECT_EQ(metrics_summary(nullptr), "");
  EXPECT_EQ(string_field(nullptr, "message", "x"), "x");
  EXPECT_EQ(string_field({{"message", 3}}, "message"), "");
}

}  // namespace
}  // namespace shadepipe::server
