// The shared secret of `serve --auth-token-file`: reading it from its file, and comparing a
// client's token with it. The comparison takes the same time whatever the bytes, so that a
// client timing its failures learns nothing of how much of its guess was right.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>

namespace shadepipe::server {

/// The token in `path`: the file's bytes without one trailing "\n" (or "\r\n"). Fails with
/// io_error when the file cannot be read and invalid_request when the token is empty, both
/// naming the file and --auth-token-file.
Result<std::string> read_token_file(const std::string& path);

/// Whether `given` equals `expected`, in a time that depends on their lengths only.
bool tokens_equal(std::string_view expected, std::string_view given);

/// Whether a request header is an auth message: an object whose "op" is "auth".
bool is_auth_message(const nlohmann::json& header);

/// What is wrong with auth message `header` as a message: a field other than "op",
/// "token" and "id", a "token" that is not a string, blobs declared. nullopt when it is well
/// formed; the error is invalid_request with the field's JSON pointer.
std::optional<Error> auth_message_problem(const nlohmann::json& header);

}  // namespace shadepipe::server
