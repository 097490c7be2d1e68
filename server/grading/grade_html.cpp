// The html format: one self-contained report for the class
// (examples/grading/README.md#the-html-report).
//
// One file that opens from disk with nothing else: the images are data: URLs of the
// reply's PNGs, the style and the one small script are inline, and a Content-Security-Policy
// (default-src 'none'; images only from data:, the style and script only by their SHA-256)
// keeps the browser from fetching anything, even were a student's text to get past the
// escaping. No timestamp or duration is written: the same results give the same bytes.
//
// The page: a class overview (a row per student, a cell per scene, sortable by name or
// score by clicking the header, or on load with #sort=score-desc and the like), then per
// student the compile errors on the student's own source lines, and per scene the
// reference | the student's render | the heatmap, the verdict, the metrics, the hint and
// the warnings. Hooks for tests and scripts: each overview cell is
// td.verdict.verdict-VERDICT with data-student and data-scene, each scene an
// article.scene with data-student, data-scene and data-verdict, each image an img with
// data-kind="reference|candidate|heatmap", each marked source line span.line.err with
// data-line; body gets data-ready="true" once the script ran and data-images="N" at the
// load event, N the number of images the browser decoded.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <map>

#include "grading/grade_formats.hpp"
#include "grading/grade_markup.hpp"
#include "protocol/reply.hpp"

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

// The style and the script, and their hashes in the Content-Security-Policy
// (tests/grading/test_report.py checks that they match: change one, change the other).
constexpr std::string_view kStyle = R"(
body{font-family:"DejaVu Sans",Arial,sans-serif;margin:0 1.5em 2em;color:#1d1d1f;background:#fafafa}
h1{font-size:1.5em;margin:.8em 0 .2em}h2{font-size:1.25em;margin:1.4em 0 .4em}h3{font-size:1.05em;margin:.2em 0 .5em}
table{border-collapse:collapse}
#overview-table th,#overview-table td{border:1px solid #ccc;padding:.25em .5em;text-align:center;font-size:.9em}
#overview-table th.sortable{cursor:pointer;text-decoration:underline dotted}
#overview-table th[aria-sort=ascending]::after{content:" \25B2"}
#overview-table th[aria-sort=descending]::after{content:" \25BC"}
#overview-table tbody th{text-align:left;font-weight:normal}
a{color:inherit}
.verdict-pass,.badge-pass{background:#d8f3dc}.verdict-warn,.badge-warn{background:#fff3bf}
.verdict-fail,.badge-fail{background:#ffc9c9}.verdict-error,.badge-error{background:#ffa8a8}
.verdict-timeout,.badge-timeout{background:#eebefa}.verdict-ungraded,.badge-ungraded{background:#dee2e6}
.badge{padding:.05em .45em;border-radius:.3em;font-size:.85em;font-weight:normal;text-transform:uppercase}
.summary,.legend{color:#555;font-size:.9em}
section.student{border-top:2px solid #888;margin-top:1.5em}
article.scene{background:#fff;border:1px solid #ddd;border-radius:.4em;padding:.6em .8em;margin:.8em 0}
.images{display:flex;flex-wrap:wrap;gap:.8em}
figure{margin:0}figcaption{font-size:.8em;color:#555;text-align:center}
img{display:block;border:1px solid #ccc;image-rendering:pixelated;max-width:100%;height:auto}
.no-image{width:256px;height:256px;display:flex;align-items:center;justify-content:center;border:1px dashed #bbb;color:#777;font-size:.85em}
table.metrics td{padding:.1em .6em .1em 0;font-size:.85em}
.hint{font-style:italic}.warnings{color:#8a5a00;font-size:.9em}.error{color:#a00}
pre.source{background:#f4f4f4;border:1px solid #ddd;padding:.4em;font-size:.8em;overflow-x:auto}
pre.source .ln{display:inline-block;width:3.5em;color:#888;user-select:none}
pre.source .err{background:#ffd6d6;font-weight:bold}
pre.source .diag{color:#a00;background:#fff0f0}
)";
constexpr std::string_view kStyleHash = "sha256-KHR8f6VE68NgmZgtdrfPh5zVBltmb/fuLeoH+2aVxnU=";

constexpr std::string_view kScript = R"(
(function () {
  var table = document.getElementById('overview-table');
  var heads = table.querySelectorAll('th.sortable');
  function sortBy(key, dir) {
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = key === 'score' ? Number(a.dataset.score) - Number(b.dataset.score) : 0;
      var n = a.dataset.student < b.dataset.student ? -1 : a.dataset.student > b.dataset.student ? 1 : 0;
      if (key === 'name') x = n;
      x = dir === 'asc' ? x : -x;
      return x !== 0 ? x : n;
    });
    rows.forEach(function (r) { body.appendChild(r); });
    heads.forEach(function (h) {
      if (h.dataset.sort === key) h.setAttribute('aria-sort', dir === 'asc' ? 'ascending' : 'descending');
      else h.removeAttribute('aria-sort');
    });
  }
  heads.forEach(function (h) {
    h.addEventListener('click', function () {
      sortBy(h.dataset.sort, h.getAttribute('aria-sort') === 'ascending' ? 'desc' : 'asc');
    });
  });
  var m = /^#sort=(name|score)-(asc|desc)$/.exec(location.hash);
  if (m) sortBy(m[1], m[2]);
  window.addEventListener('load', function () {
    var shown = 0;
    document.querySelectorAll('img').forEach(function (i) {
      if (i.complete && i.naturalWidth > 0) shown++;
    });
    document.body.dataset.images = String(shown);
  });
  document.body.dataset.ready = 'true';
})();
)";
constexpr std::string_view kScriptHash = "sha256-ikumM5gxbcITGUxXqUFEoveURcZbi/58eglgTt5SLJI=";

/// Appends to a string: the report is built in memory, then written at once.
class Html {
 public:
  Html& raw(std::string_view s) {
    out_ += s;
    return *this;
  }
  Html& text(std::string_view s) { return raw(markup_text(s)); }
  Html& attr(std::string_view name, std::string_view value) {
    return raw(" ").raw(name).raw("=\"").raw(markup_attribute(value)).raw("\"");
  }
  const std::string& str() const { return out_; }

 private:
  std::string out_;
};

/// The width and height of a PNG from its IHDR chunk; 0, 0 when `png` is not one.
std::array<std::uint32_t, 2> png_size(const std::string& png) {
  if (png.size() < 24 || png.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return {0, 0};
  auto u32 = [&png](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(png[at + k]);
    return v;
  };
  return {u32(16), u32(20)};
}

/// `v` with 4 significant digits, or with `decimals` decimals.
std::string number_text(double v, int decimals = -1) {
  char buf[32];
  if (decimals < 0)
    std::snprintf(buf, sizeof buf, "%.4g", v);
  else
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string upper_verdict(const std::string& v) {
  if (v == "pass") return v;
  std::string u = v;
  for (char& c : u)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return u;
}

/// `name` as text with a line break opportunity after each "_" (scene names are long).
std::string breakable(const std::string& name) {
  std::string out;
  for (const char c : markup_text(name)) {
    out += c;
    if (c == '_') out += "<wbr>";
  }
  return out;
}

std::string student_id(std::size_t i) {
  return "st-" + std::to_string(i);
}

std::string scene_id(std::size_t i, std::size_t k) {
  return student_id(i) + "-sc-" + std::to_string(k);
}

std::string listing_id(std::size_t i, std::size_t j) {
  return student_id(i) + "-err-" + std::to_string(j);
}

void overview(Html& h, const GradeResults& results) {
  const Assignment& a = *results.assignment;
  h.raw("<section id=\"overview\">\n<h2>Class overview</h2>\n<table id=\"overview-table\">\n")
      .raw("<thead><tr><th class=\"sortable\" data-sort=\"name\" scope=\"col\">student</th>")
      .raw("<th class=\"sortable\" data-sort=\"score\" scope=\"col\">score</th>");
  for (const GradedScene& s : a.scenes)
    h.raw("<th scope=\"col\"")
        .attr("title", s.program + ", " + score_text(s.points) + " points")
        .raw(">")
        .raw(breakable(s.name))
        .raw("</th>");
  h.raw("</tr></thead>\n<tbody>\n");
  for (std::size_t i = 0; i < results.students.size(); ++i) {
    const StudentResult& st = results.students[i];
    const std::string& name = st.submission.name;
    h.raw("<tr")
        .attr("data-student", name)
        .attr("data-score", score_text(st.score()))
        .raw("><th scope=\"row\"><a")
        .attr("href", "#" + student_id(i))
        .raw(">")
        .text(name)
        .raw("</a></th><td class=\"score\">")
        .text(score_text(st.score()) + "/" + score_text(a.max_score()))
        .raw("</td>");
    for (std::size_t k = 0; k < a.scenes.size(); ++k) {
      const std::string& v = st.scenes[k].verdict;
      h.raw("<td")
          .attr("class", "verdict verdict-" + v)
          .attr("data-student", name)
          .attr("data-scene", a.scenes[k].name)
          .raw("><a")
          .attr("href", "#" + scene_id(i, k))
          .raw(">")
          .text(upper_verdict(v))
          .raw("</a></td>");
    }
    h.raw("</tr>\n");
  }
  h.raw("</tbody>\n</table>\n<p class=\"legend\">pass: full points; warn: close, ")
      .text(score_text(a.warn_credit * 100.0))
      .raw(
          "% of the points; fail: differs from the reference; error: does not compile or "
          "link, or crashed; timeout: did not finish in time (all three earn nothing); "
          "ungraded: a file is missing or the grader failed (not the student's result). "
          "Click a column header to sort, a cell for the scene.</p>\n</section>\n");
}

/// The student's source with the lines the diagnostics point at marked and their messages
/// under them: the whole file up to 120 lines, else 5 lines around each diagnostic.
void source_listing(Html& h, const CompileDiagnostics& d) {
  if (d.source.empty()) return;
  const std::size_t n = d.source.size();
  std::map<std::size_t, std::vector<const SourceDiagnostic*>> at;
  for (const SourceDiagnostic& s : d.diagnostics)
    if (s.line > 0) at[std::min<std::size_t>(static_cast<std::size_t>(s.line), n)].push_back(&s);
  std::vector<bool> show(n + 1, n <= 120);
  for (const auto& [line, _] : at)
    for (std::size_t l = line > 5 ? line - 5 : 1; l <= std::min(n, line + 5); ++l) show[l] = true;
  h.raw("<pre class=\"source\">");
  bool gap = false;
  for (std::size_t l = 1; l <= n; ++l) {
    if (!show[l]) {
      if (!gap) h.raw("<span class=\"gap\">\xE2\x80\xA6</span>\n");
      gap = true;
      continue;
    }
    gap = false;
    const auto marks = at.find(l);
    const std::string line = std::to_string(l);
    h.raw("<span")
        .attr("class", marks == at.end() ? "line" : "line err")
        .attr("data-line", line)
        .raw("><span class=\"ln\">")
        .raw(line)
        .raw("</span>")
        .text(d.source[l - 1])
        .raw("</span>\n");
    if (marks == at.end()) continue;
    for (const SourceDiagnostic* s : marks->second) {
      std::string where = "line " + std::to_string(s->line);
      if (s->column > 0) where += ", column " + std::to_string(s->column);
      h.raw("<span class=\"diag\">").text(s->severity + " (" + where + "): " + s->message);
      h.raw("</span>\n");
    }
  }
  h.raw("</pre>\n");
}

void compile_errors(Html& h, const GradeResults& results, const StudentResult& st, std::size_t i) {
  bool any = false;
  for (std::size_t j = 0; j < st.errors.size(); ++j) {
    const ojson& e = st.errors[j];
    const auto d = compile_diagnostics(results, st, string_field(e, "program"), e);
    if (!d) continue;
    if (!any) h.raw("<div class=\"compile-errors\">\n<h3>Compile errors</h3>\n");
    any = true;
    const std::string what =
        d->stage == "link" ? "does not link" : "(" + d->stage + " shader) does not compile";
    h.raw("<div class=\"compile-error\"")
        .attr("id", listing_id(i, j))
        .attr("data-program", d->program)
        .attr("data-stage", d->stage)
        .raw(">\n<p>Program <b>")
        .text(d->program)
        .raw("</b>");
    if (!d->file.empty()) h.raw(", <code>").text(d->file).raw("</code>");
    h.raw(" ").text(what).raw(":</p>\n<p class=\"error\">").text(d->message).raw("</p>\n");
    source_listing(h, *d);
    bool unplaced = false;
    for (const SourceDiagnostic& s : d->diagnostics) {
      if (s.line > 0 && !d->source.empty()) continue;
      if (!unplaced) h.raw("<ul class=\"diagnostics\">\n");
      unplaced = true;
      h.raw("<li>").text(s.severity + ": " + s.message).raw("</li>\n");
    }
    if (unplaced) h.raw("</ul>\n");
    h.raw("</div>\n");
  }
  if (any) h.raw("</div>\n");
}

void image(Html& h, const std::string& png, const char* kind, const char* caption,
           const std::string& scene) {
  h.raw("<figure>");
  if (png.empty()) {
    h.raw("<div class=\"no-image\">no ").raw(caption).raw(" image</div>");
  } else {
    const auto [w, hgt] = png_size(png);
    h.raw("<img").attr("data-kind", kind).attr("alt", std::string(caption) + ": " + scene);
    if (w > 0) h.attr("width", std::to_string(w)).attr("height", std::to_string(hgt));
    h.raw(" src=\"data:image/png;base64,").raw(base64_encode(png)).raw("\">");
  }
  h.raw("<figcaption>").raw(caption).raw("</figcaption></figure>");
}

void metrics_table(Html& h, const ojson& m) {
  if (!m.is_object()) return;
  h.raw("<table class=\"metrics\">\n");
  auto row = [&h](const char* name, const std::string& value) {
    h.raw("<tr><td>").raw(name).raw("</td><td>").text(value).raw("</td></tr>\n");
  };
  row("largest difference",
      std::to_string(static_cast<int>(metric(m, "max_levels").value_or(0))) + "/255 levels");
  if (const auto at = m.find("max_error_at"); at != m.end() && at->is_object())
    row("at", "x " + number_text(metric(*at, "x").value_or(0)) + ", y " +
                  number_text(metric(*at, "y").value_or(0)) + ", channel " +
                  string_field(*at, "channel", "?"));
  row("pixels over the fail tolerance", score_text(metric(m, "fail_percent").value_or(0)) + "%");
  row("pixels over the warn tolerance", score_text(metric(m, "warn_percent").value_or(0)) + "%");
  row("mean error", number_text(metric(m, "mean_error").value_or(0)));
  row("RMSE", number_text(metric(m, "rmse").value_or(0)));
  const auto psnr = metric(m, "psnr");
  row("PSNR", psnr ? number_text(*psnr, 2) + " dB" : std::string("infinite (identical)"));
  h.raw("</table>\n");
}

void scene_article(Html& h, const GradeResults& results, const StudentResult& st, std::size_t i,
                   std::size_t k) {
  const GradedScene& scene = results.assignment->scenes[k];
  const SceneOutcome& o = st.scenes[k];
  h.raw("<article class=\"scene\"")
      .attr("id", scene_id(i, k))
      .attr("data-student", st.submission.name)
      .attr("data-scene", scene.name)
      .attr("data-verdict", o.verdict)
      .raw(">\n<h3>")
      .text(scene.name)
      .raw(" <span")
      .attr("class", "badge badge-" + o.verdict)
      .raw(">")
      .text(o.verdict)
      .raw("</span> <span class=\"points\">")
      .text(score_text(o.earned) + "/" + score_text(scene.points) + " points")
      .raw("</span></h3>\n");
  if (!o.images.candidate.empty() || !o.images.reference.empty() || !o.images.heatmap.empty()) {
    h.raw("<div class=\"images\">");
    image(h, o.images.reference, "reference", "reference", scene.name);
    image(h, o.images.candidate, "candidate", "student", scene.name);
    image(h, o.images.heatmap, "heatmap", "heatmap", scene.name);
    h.raw("</div>\n");
  }
  metrics_table(h, o.metrics);
  if (!o.error.is_null()) {
    h.raw("<p class=\"error\">");
    if (o.verdict == "ungraded") h.raw("Not graded (not the student's result): ");
    h.text(string_field(o.error, "code", "error") + ": " + string_field(o.error, "message"));
    const std::string code = string_field(o.error, "code");
    if (code == "shader_compile" || code == "shader_link")
      for (std::size_t j = 0; j < st.errors.size(); ++j)
        if (string_field(st.errors[j], "program") == scene.program)
          h.raw(" <a").attr("href", "#" + listing_id(i, j)).raw(">on the source</a>");
    h.raw("</p>\n");
  }
  if (o.verdict != "pass" && o.verdict != "ungraded" && !scene.hint.empty())
    h.raw("<p class=\"hint\">Hint: ").text(scene.hint).raw("</p>\n");
  if (!o.warnings.empty()) {
    h.raw("<ul class=\"warnings\">\n");
    for (const std::string& w : o.warnings) h.raw("<li>").text(w).raw("</li>\n");
    h.raw("</ul>\n");
  }
  h.raw("</article>\n");
}

}  // namespace

Status write_html(const GradeResults& results, const fs::path& file) {
  const Assignment& a = *results.assignment;
  std::map<std::string, std::size_t> counts;
  for (const StudentResult& st : results.students)
    for (const SceneOutcome& o : st.scenes) ++counts[o.verdict];
  Html h;
  h.raw("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n")
      .raw("<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; ")
      .raw("img-src data:; style-src '")
      .raw(kStyleHash)
      .raw("'; script-src '")
      .raw(kScriptHash)
      .raw("'; base-uri 'none'; form-action 'none'\">\n")
      .raw("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>")
      .text(a.title)
      .raw(": grading report</title>\n<style>")
      .raw(kStyle)
      .raw("</style>\n</head>\n<body>\n<header>\n<h1>")
      .text(a.title)
      .raw("</h1>\n<p class=\"summary\">")
      .text(std::to_string(results.students.size()) + " submission" +
            (results.students.size() == 1 ? "" : "s") + " x " + std::to_string(a.scenes.size()) +
            " scenes, " + score_text(a.max_score()) + " points each.");
  for (const char* v : {"pass", "warn", "fail", "error", "timeout", "ungraded"})
    if (const auto c = counts.find(v); c != counts.end())
      h.raw(" <span")
          .attr("class", std::string("badge badge-") + v)
          .raw(">")
          .raw(v)
          .raw(" ")
          .raw(std::to_string(c->second))
          .raw("</span>");
  h.raw("</p>\n</header>\n<main>\n");
  overview(h, results);
  for (std::size_t i = 0; i < results.students.size(); ++i) {
    const StudentResult& st = results.students[i];
    h.raw("<section class=\"student\"")
        .attr("id", student_id(i))
        .attr("data-student", st.submission.name)
        .attr("data-score", score_text(st.score()))
        .raw(">\n<h2>")
        .text(st.submission.name)
        .raw(" <span class=\"score\">")
        .text(score_text(st.score()) + "/" + score_text(a.max_score()))
        .raw("</span></h2>\n");
    if (!st.gradable())
      h.raw("<p class=\"error\">Not graded in full: ").text(st.ungraded_reason()).raw("</p>\n");
    compile_errors(h, results, st, i);
    for (std::size_t k = 0; k < a.scenes.size(); ++k) scene_article(h, results, st, i, k);
    h.raw("</section>\n");
  }
  h.raw("</main>\n<script>").raw(kScript).raw("</script>\n</body>\n</html>\n");
  return write_bytes(file, h.str());
}

}  // namespace shadepipe::server
