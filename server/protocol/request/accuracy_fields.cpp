#include "protocol/request/accuracy_fields.hpp"

#include <shadepipe/json/reader.hpp>

namespace shadepipe::server::request_detail {

std::optional<AccuracyRequest> read_accuracy(const nlohmann::json& j,
                                             const std::vector<std::size_t>& object_sources,
                                             int max_msaa) {
  const auto it = j.find("accuracy");
  if (it == j.end()) return std::nullopt;
  AccuracyRequest r;
  r.budget = json_reader::positive(json_reader::Field{&*it, "/accuracy"});
  r.msaa = !j.contains("msaa");
  r.max_samples = max_msaa;
  const auto objects = j.find("objects");
  for (const std::size_t source : object_sources) {
    AccuracyFreedom free;
    if (objects != j.end() && objects->is_array() && source < objects->size()) {
      const auto& object = (*objects)[source];
      const auto mesh = object.find("mesh");
      if (mesh != object.end() && mesh->is_object()) {
        free.slices = !mesh->contains("slices");
        free.stacks = !mesh->contains("stacks");
        free.exact = !mesh->contains("exact");
      }
    }
    r.objects.push_back(free);
  }
  return r;
}

}  // namespace shadepipe::server::request_detail
