// The request field "accuracy" (api/REQUEST.md, "Accuracy"): the budget, and which of the
// fields the accuracy model may choose were left out of the request (a field given
// explicitly is always kept). The request top level (request.cpp) reads it after the
// objects; the service plans and applies it (shadepipe::plan_accuracy).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/accuracy.hpp>

namespace shadepipe::server::request_detail {

/// The accuracy request of `j`, or nullopt without "accuracy". `object_sources` maps scene
/// objects to the request's "objects" (Request::object_sources); `max_msaa` is the server's
/// --max-msaa (the service lowers it to the context's GL_MAX_SAMPLES). Throws
/// json_reader::JsonFailure (invalid_request) naming "/accuracy" when it is not a positive
/// number.
std::optional<AccuracyRequest> read_accuracy(const nlohmann::json& j,
                                             const std::vector<std::size_t>& object_sources,
                                             int max_msaa);

}  // namespace shadepipe::server::request_detail
