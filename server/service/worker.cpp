#include "service/worker.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/gltf.hpp>

#include "protocol/compare_report.hpp"
#include "protocol/reply.hpp"
#include "service/exit_codes.hpp"
#include "service/mesa_disk_cache.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {

namespace {

using nlohmann::json;
using ojson = ReplyJson;
using Clock = std::chrono::steady_clock;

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

bool send(int fd, const ojson& header, const std::vector<ReplyImage>& images = {}) {
  std::string line = dump_line(header);
  line.push_back('\n');
  if (!write_all(fd, line)) return false;
  for (const ReplyImage& image : images)
    if (!write_all(fd, image.png)) return false;
  return true;
}

/// A result message: the reply body's fields, the stats, and the images (sent as blobs).
std::pair<ojson, std::vector<ReplyImage>> result_message(ReplyBody body, ojson stats) {
  ojson names = ojson::array(), lengths = ojson::array(), types = ojson::array();
  for (const ReplyImage& image : body.images) {
    names.push_back(image.name);
    lengths.push_back(image.png.size());
    types.push_back(image.type);
  }
  ojson out = {{"kind", "result"},          {"ok", true},      {"fields", std::move(body.fields)},
               {"stats", std::move(stats)}, {"images", names}, {"blobs", lengths}};
  out["types"] = std::move(types);
  return {std::move(out), std::move(body.images)};
}

/// Serves one forwarded request: the result header and the images that follow it.
std::pair<ojson, std::vector<ReplyImage>> serve_one(RenderService& service,
                                                    const WorkerConfig& config,
                                                    GltfCache& gltf_cache, const Result<json>& doc,
                                                    double parse_ms,
                                                    const std::vector<std::string>& blobs) {
  const auto t0 = Clock::now();
  auto fail = [](const Error& e) {
    return std::pair<ojson, std::vector<ReplyImage>>{
        {{"kind", "result"}, {"ok", false}, {"error", to_json(reply_error(e))}}, {}};
  };
  const long pid = static_cast<long>(::getpid());
  if (!doc) return fail(doc.error());
  auto request = parse_request(doc.value(), config.limits, blob_views(blobs),
                               ParseContext{config.asset_root, &gltf_cache});
  if (!request) return fail(request.error());
  parse_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  if (request->op == Op::compare) {
    auto outcome = service.compare(request.value());
    if (!outcome) return fail(outcome.error());
    const CompareOutcome& out = outcome.value();
    return result_message(compare_reply_body(out, request->compare->tolerance),
                          worker_stats_json({&out.candidate, &out.reference}, parse_ms, pid));
  }
  auto result = service.render(request.value());
  if (!result) return fail(result.error());
  return result_message(render_reply_body(result.value()),
                        worker_stats_json({&result.value()}, parse_ms, pid));
}

/// The address space this process maps now, in bytes (the first field of /proc/self/statm).
std::uint64_t mapped_bytes() {
  unsigned long long pages = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%llu", &pages) != 1) pages = 0;
    std::fclose(f);
  }
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

/// RLIMIT_AS at `bytes`, raised to what is mapped now plus 64 MiB if it is below that.
void cap_address_space(std::uint64_t bytes) {
  const std::uint64_t floor = mapped_bytes() + (std::uint64_t{64} << 20);
  rlimit limit{};
  limit.rlim_cur = limit.rlim_max = static_cast<rlim_t>(std::max(bytes, floor));
  (void)::setrlimit(RLIMIT_AS, &limit);
}

}  // namespace

int run_worker(int fd, const WorkerConfig& config) {
  auto refuse = [fd](const Error& e) {
    (void)send(fd, {{"kind", "hello"},
                    {"ok", false},
                    {"pid", ::getpid()},
                    {"error", to_json(reply_error(e))}});
    return kExitBackend;
  };
  // The sandbox's first step binds the threads made after it: before the context starts
  // llvmpipe's.
  SandboxState sandbox;
  if (config.sandbox == SandboxMode::automatic) {
    // The caches' folders must exist to be granted (the renderer makes its own lazily).
    std::error_code ec;
    if (!config.renderer.shader_cache_dir.empty())
      std::filesystem::create_directories(config.renderer.shader_cache_dir, ec);
    auto confined = confine_file_system(worker_sandbox_paths(
        config.asset_root, {config.renderer.shader_cache_dir, mesa_disk_cache_dir()}));
    if (!confined) return refuse(confined.error());
    sandbox = confined.value();
  }
  auto service = RenderService::create(config.context, true, config.renderer);
  if (!service) return refuse(service.error());
  service.value()->set_parallel_encode(config.parallel_encode);
  if (config.memory_limit > 0) {
    // Under the cap a compatibility context might not fit any more: make it first.
    (void)service.value()->prepare(GlProfile::compatibility);
    cap_address_space(config.memory_limit);
  }
  if (config.sandbox == SandboxMode::automatic) {
    if (auto s = install_syscall_filter(sandbox); !s) return refuse(s.error());
  }
  if (config.sandbox_probe != nullptr) config.sandbox_probe(sandbox);
  Context& c = *service.value()->context();
  if (!send(fd, {{"kind", "hello"},
                 {"ok", true},
                 {"pid", ::getpid()},
                 {"backend", std::string(to_string(c.backend()))},
                 {"gl_vendor", c.gl_vendor()},
                 {"gl_renderer", c.gl_renderer()},
                 {"gl_version", c.gl_version()},
                 {"glsl_version", c.glsl_version()},
                 {"max_samples", c.max_samples()},
                 {"max_image_size", c.max_image_size()},
                 {"sandbox", to_json(config.sandbox, sandbox)}})) {
    return kExitIo;
  }

  GltfCache gltf_cache;  // one model sent for many requests is parsed once per worker
  FrameReader reader(config.frame);
  Result<json> doc = json();
  double parse_ms = 0;
  std::vector<char> buffer(std::size_t{1} << 16);
  for (;;) {
    while (auto event = reader.next()) {
      if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
        // The supervisor validated this header; it parses, and declares its blobs, the
        // same way again here.
        const auto t0 = Clock::now();
        doc = parse_json_text(h->text, config.json);
        parse_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        reader.expect_blobs(doc ? declared_blob_lengths(doc.value())
                                : std::vector<std::uint64_t>{});
      } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
        if (!send(fd, {{"kind", "started"}})) return kExitIo;
        auto [result, images] =
            serve_one(*service.value(), config, gltf_cache, doc, parse_ms, m->blobs);
        if (!send(fd, result, images)) return kExitIo;
      } else {
        return kExitIo;  // the supervisor never sends a broken frame
      }
    }
    if (reader.done()) return kExitOk;
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return kExitIo;
    }
    if (n == 0) {
      reader.finish();  // the supervisor is done with us; next() reports what was cut short
      continue;
    }
    reader.feed({buffer.data(), static_cast<std::size_t>(n)});
  }
}

}  // namespace shadepipe::server

namespace shadepipe::server {

std::vector<std::span<const std::uint8_t>> blob_views(const std::vector<std::string>& blobs) {
  std::vector<std::span<const std::uint8_t>> views;
  views.reserve(blobs.size());
  for (const std::string& b : blobs)
    views.emplace_back(reinterpret_cast<const std::uint8_t*>(b.data()), b.size());
  return views;
}

}  // namespace shadepipe::server
