#include "grading/grade_markup.hpp"

#include <cstdint>
#include <cstdio>
#include <fstream>

namespace shadepipe::server {

namespace {

using ojson = nlohmann::ordered_json;

constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD

/// The length of the valid UTF-8 sequence at `s[i]` and its code point, or 0.
std::size_t utf8_sequence(std::string_view s, std::size_t i, std::uint32_t& cp) {
  const auto byte = [&s](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b = byte(i);
  std::size_t n = 0;
  if (b < 0x80) {
    cp = b;
    return 1;
  }
  if (b >= 0xC2 && b <= 0xDF) {
    n = 2;
    cp = b & 0x1Fu;
  } else if (b >= 0xE0 && b <= 0xEF) {
    n = 3;
    cp = b & 0x0Fu;
  } else if (b >= 0xF0 && b <= 0xF4) {
    n = 4;
    cp = b & 0x07u;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0u) != 0x80u) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3Fu);
  }
  const std::uint32_t least = n == 2 ? 0x80 : n == 3 ? 0x800 : 0x10000;
  if (cp < least || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

/// Whether XML 1.0 and HTML both take code point `cp` as text (tab, newline and carriage
/// return are handled apart).
bool printable(std::uint32_t cp) {
  if (cp < 0x20 || (cp >= 0x7F && cp <= 0x9F)) return false;
  return cp != 0xFFFE && cp != 0xFFFF;
}

/// markup_text() and markup_attribute().
std::string escape(std::string_view text, bool attribute) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    std::uint32_t cp = 0;
    const std::size_t n = utf8_sequence(text, i, cp);
    if (n == 0) {
      out += kReplacement;
      ++i;
      continue;
    }
    switch (cp) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += attribute ? "&quot;" : "\"";
        break;
      case '\t':
        out += attribute ? "&#9;" : "\t";
        break;
      case '\n':
        out += attribute ? "&#10;" : "\n";
        break;
      case '\r':
        out += "&#13;";
        break;
      default:
        if (printable(cp))
          out.append(text.substr(i, n));
        else
          out += kReplacement;
    }
    i += n;
  }
  return out;
}

}  // namespace

std::vector<std::string> read_lines(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<std::string> lines;
  std::string line;
  while (in && std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
  }
  return lines;
}

std::string markup_text(std::string_view text) {
  return escape(text, false);
}

std::string markup_attribute(std::string_view text) {
  return escape(text, true);
}

std::optional<CompileDiagnostics> compile_diagnostics(const GradeResults& results,
                                                      const StudentResult& student,
                                                      const std::string& program,
                                                      const ojson& error) {
  const std::string code = string_field(error, "code");
  if (code != "shader_compile" && code != "shader_link") return std::nullopt;
  CompileDiagnostics d;
  d.program = program;
  d.stage = string_field(error, "stage", code == "shader_link" ? "link" : "");
  d.message = string_field(error, "message");
  const auto p = results.assignment->programs.find(program);
  if (p != results.assignment->programs.end()) {
    if (d.stage == "vertex") d.file = p->second.vertex_file;
    if (d.stage == "fragment") d.file = p->second.fragment_file;
  }
  if (!d.file.empty()) d.source = read_lines(student.submission.dir / d.file);
  if (const auto e = error.find("errors"); e != error.end() && e->is_array()) {
    for (const ojson& entry : *e) {
      if (!entry.is_object()) continue;
      SourceDiagnostic s;
      if (const auto l = entry.find("line"); l != entry.end() && l->is_number_integer())
        s.line = l->get<int>();
      if (const auto c = entry.find("column"); c != entry.end() && c->is_number_integer())
        s.column = c->get<int>();
      s.severity = string_field(entry, "severity", "error");
      s.message = string_field(entry, "message");
      d.diagnostics.push_back(std::move(s));
    }
  }
  return d;
}

std::optional<double> metric(const ojson& m, const char* key) {
  if (!m.is_object()) return std::nullopt;
  const auto v = m.find(key);
  if (v == m.end() || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

std::string string_field(const ojson& j, const char* key, const std::string& fallback) {
  if (!j.is_object()) return fallback;
  const auto v = j.find(key);
  return v != j.end() && v->is_string() ? v->get<std::string>() : fallback;
}

std::string metrics_summary(const ojson& metrics) {
  if (!metrics.is_object()) return {};
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "max %d/255, %s%% of the pixels over the fail tolerance (%s%% over warn)",
                static_cast<int>(metric(metrics, "max_levels").value_or(0)),
                score_text(metric(metrics, "fail_percent").value_or(0)).c_str(),
                score_text(metric(metrics, "warn_percent").value_or(0)).c_str());
  return buf;
}

std::string slug(std::string_view title) {
  std::string out;
  bool dash = false;
  for (const char c : title) {
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    const bool upper = c >= 'A' && c <= 'Z';
    if (alnum || upper) {
      if (dash && !out.empty()) out += '-';
      out += upper ? static_cast<char>(c - 'A' + 'a') : c;
      dash = false;
    } else {
      dash = true;
    }
  }
  return out.empty() ? "assignment" : out;
}

}  // namespace shadepipe::server
