#include "service/worker_channel.hpp"

#include <unistd.h>

#include <cerrno>
#include <string>
#include <string_view>

namespace shadepipe::server {

namespace {

bool write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

}  // namespace

bool WorkerChannel::send(const ReplyJson& header, const std::vector<ReplyImage>& images) {
  std::string line = dump_line(header);
  line.push_back('\n');
  std::lock_guard lock(mutex_);
  if (!write_all(fd_, line)) return false;
  for (const ReplyImage& image : images)
    if (!write_all(fd_, image.png)) return false;
  return true;
}

bool WorkerChannel::send_result(ReplyBody body, ReplyJson stats) {
  ReplyJson names = ReplyJson::array(), lengths = ReplyJson::array(), types = ReplyJson::array();
  for (const ReplyImage& image : body.images) {
    names.push_back(image.name);
    lengths.push_back(image.png.size());
    types.push_back(image.type);
  }
  ReplyJson out = {
      {"kind", "result"},          {"ok", true},      {"fields", std::move(body.fields)},
      {"stats", std::move(stats)}, {"images", names}, {"blobs", lengths}};
  out["types"] = std::move(types);
  return send(out, body.images);
}

bool WorkerChannel::send_error(const Error& error) {
  return send({{"kind", "result"}, {"ok", false}, {"error", to_json(reply_error(error))}});
}

}  // namespace shadepipe::server
