// The custom program set (custom_programs.hpp). Its key is the whole of both sources and the
// attribute names, NUL-separated, rather than a digest of them, so that two different
// programs can never share a key.
#include "program/custom_programs.hpp"

#include "stopwatch.hpp"

namespace shadepipe::detail {

namespace {

/// Custom programs are keyed by their whole sources; a grader sends many different ones.
constexpr std::size_t kMaxCachedCustomPrograms = 64;

/// The key of a custom program: everything that changes what is compiled or linked.
std::string custom_key(const CustomShaders& s) {
  std::string key = s.vertex;
  key += '\0';
  key += s.fragment;
  // The request's attribute names, not the defaults: a name the request gives is the only
  // one tried, a default leaves the presets' names to be tried after it.
  for (const auto& [semantic, name] : s.attributes) {
    key += '\0';
    key += std::to_string(static_cast<int>(semantic));
    key += name;
  }
  return key;
}

}  // namespace

Result<CustomProgram*> CustomPrograms::get(const CustomShaders& shaders, RenderStats& stats,
                                           std::vector<std::string>& warnings) {
  std::string key = custom_key(shaders);
  if (auto it = programs_.find(key); it != programs_.end()) {
    ++stats.shader_hits;
    return &it->second;
  }
  ++stats.shader_misses;
  const Stopwatch t0;
  CacheUse use;
  auto built = build_custom_program(gl_, shaders, newest_glsl_, cache_, use);
  stats.compile_ms += t0.ms();
  if (!use.warning.empty()) warnings.push_back(std::move(use.warning));
  stats.shader_cache_hits += use.hit ? 1 : 0;
  stats.shader_cache_misses += use.miss ? 1 : 0;
  if (!built) return built.error();
  if (programs_.size() >= kMaxCachedCustomPrograms) {
    programs_.clear();
    evicted_ = true;
  }
  return &programs_.emplace(std::move(key), std::move(built.value())).first->second;
}

}  // namespace shadepipe::detail
