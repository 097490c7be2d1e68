#include "service/access_token.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include <shadepipe/json/json_text.hpp>

namespace shadepipe::server {

Result<std::string> read_token_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return make_error(ErrorCode::io_error,
                      "--auth-token-file " + path + " cannot be read: " + std::strerror(errno));
  }
  std::string token((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    return make_error(ErrorCode::io_error, "--auth-token-file " + path + " cannot be read");
  }
  if (token.ends_with('\n')) token.pop_back();
  if (token.ends_with('\r')) token.pop_back();
  if (token.empty()) {
    return make_error(ErrorCode::invalid_request,
                      "--auth-token-file " + path + " holds no token (the file is empty)");
  }
  return token;
}

bool tokens_equal(std::string_view expected, std::string_view given) {
  // Every byte of `given` is compared (against `expected` repeated, where `given` is the
  // longer), and the lengths are folded into the same sum: no early exit reveals a prefix.
  unsigned diff = expected.size() == given.size() ? 0U : 1U;
  if (expected.empty()) return false;
  for (std::size_t i = 0; i < given.size(); ++i) {
    diff |= static_cast<unsigned char>(expected[i % expected.size()]) ^
            static_cast<unsigned char>(given[i]);
  }
  return diff == 0;
}

bool is_auth_message(const nlohmann::json& header) {
  if (!header.is_object()) return false;
  const auto op = header.find("op");
  return op != header.end() && op->is_string() && op->get_ref<const std::string&>() == "auth";
}

std::optional<Error> auth_message_problem(const nlohmann::json& header) {
  for (const auto& [key, value] : header.items()) {
    if (key == "blobs" && value.is_array() && value.empty()) continue;
    if (key != "op" && key != "token" && key != "id") {
      return make_error(ErrorCode::invalid_request,
                        "an auth message has only \"op\", \"token\" and \"id\"; \"" + key +
                            "\" is not one of them",
                        pointer_append("", key));
    }
  }
  const auto token = header.find("token");
  if (token == header.end() || !token->is_string()) {
    return make_error(ErrorCode::invalid_request, "an auth message needs \"token\", a string",
                      "/token");
  }
  return std::nullopt;
}

}  // namespace shadepipe::server
