// parse_request as the request tests with blobs call it: the parsed request, or the error
// of a rejected one, with a test failure when the outcome is the other.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "protocol/request.hpp"

namespace shadepipe::server::testing {

using Bytes = std::vector<std::uint8_t>;

inline Result<Request> parse(const nlohmann::json& j, const std::vector<Bytes>& blobs = {},
                             const ParseContext& context = {}, const RequestLimits& limits = {}) {
  std::vector<std::span<const std::uint8_t>> spans(blobs.begin(), blobs.end());
  return parse_request(j, limits, spans, context);
}

inline Request parse_ok(const nlohmann::json& j, const std::vector<Bytes>& blobs = {},
                        const ParseContext& context = {}, const RequestLimits& limits = {}) {
  auto r = parse(j, blobs, context, limits);
  if (!r.ok()) {
    ADD_FAILURE() << "rejected: " << to_string(r.error().code) << " " << r.error().message << " at "
                  << r.error().path;
    return {};
  }
  return std::move(r).value();
}

inline Error parse_fail(const nlohmann::json& j, const std::vector<Bytes>& blobs = {},
                        const ParseContext& context = {}, const RequestLimits& limits = {}) {
  auto r = parse(j, blobs, context, limits);
  if (r.ok()) {
    ADD_FAILURE() << "accepted: " << j.dump();
    return {};
  }
  return r.error();
}

}  // namespace shadepipe::server::testing
