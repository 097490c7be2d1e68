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
#include "service/encode_stage.hpp"
#include "service/exit_codes.hpp"
#include "service/mesa_disk_cache.hpp"
#include "service/render_service.hpp"
#include "service/worker_channel.hpp"

namespace shadepipe::server {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// Serves one forwarded request. A render to PNG is drawn here and handed to the encode
/// stage, which encodes it and sends its result while this thread goes on to the next
/// request; anything else (an error, a compare, a float format) is answered here once the
/// stage is idle, so results keep the order of the requests. False when the channel broke.
bool serve_one(RenderService& service, const WorkerConfig& config, GltfCache& gltf_cache,
               const Result<json>& doc, double parse_ms, const std::vector<std::string>& blobs,
               WorkerChannel& channel, EncodeStage& stage, Image& spare) {
  const auto t0 = Clock::now();
  auto fail = [&](const Error& e) { return stage.wait_idle(spare) && channel.send_error(e); };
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
    return stage.wait_idle(spare) &&
           channel.send_result(compare_reply_body(out, request->compare->tolerance),
                               worker_stats_json({&out.candidate, &out.reference}, parse_ms, pid));
  }
  if (request->output.format != ImageFormat::png) {
    auto result = service.render(request.value());
    if (!result) return fail(result.error());
    return stage.wait_idle(spare) &&
           channel.send_result(render_reply_body(result.value()),
                               worker_stats_json({&result.value()}, parse_ms, pid));
  }
  auto drawn = service.draw_only(request.value());
  if (!drawn) return fail(drawn.error());
  if (!stage.wait_idle(spare)) return false;
  service.take_image(spare);
  // "ready" before the stage can send this request's result: the supervisor may now send
  // the next request, and reads this one's result after it.
  if (!channel.send({{"kind", "ready"}})) return false;
  stage.start({std::move(drawn.value()), std::move(spare), service.png_options_for(request->output),
               parse_ms});
  return true;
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
  WorkerChannel channel(fd);
  auto refuse = [&channel](const Error& e) {
    (void)channel.send({{"kind", "hello"},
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
  // Its thread (and stack) exists before the address-space cap, like the contexts.
  EncodeStage stage(channel, static_cast<long>(::getpid()));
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
  if (!channel.send({{"kind", "hello"},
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
  Image spare;           // the storage the stage gives back, for the next draw to read back into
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
        if (!channel.send({{"kind", "started"}})) return kExitIo;
        if (!serve_one(*service.value(), config, gltf_cache, doc, parse_ms, m->blobs, channel,
                       stage, spare))
          return kExitIo;
      } else {
        return kExitIo;  // the supervisor never sends a broken frame
      }
    }
    if (reader.done()) return stage.wait_idle(spare) ? kExitOk : kExitIo;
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
