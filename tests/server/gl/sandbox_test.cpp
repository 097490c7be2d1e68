// GL tier: the render worker's sandbox (service/sandbox.hpp), seen from inside a real
// worker. The test forks a process that runs run_worker() as the supervisor's children do,
// with the test-only probe: once the sandbox is up and the context exists, the probe tries
// what a shader that took over the driver would try (writing files outside the caches,
// reading outside the allowed folders, opening sockets, exec, fork, signalling the parent,
// ptrace, namespaces, mount) and reports each outcome on a pipe. Then the worker says hello
// and renders a request over its channel, to show that rendering works inside the sandbox.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/mount.h>
#include <sys/ptrace.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "gl_fixture.hpp"
#include "service/sandbox.hpp"
#include "service/worker.hpp"

namespace shadepipe::server {
namespace {

namespace fs = std::filesystem;

/// Where the probe writes its findings in the worker (a descriptor the worker leaves open).
constexpr int kProbeFd = 100;

/// "errno" of a call that returned -1, "ok" otherwise.
std::string outcome(long rc) {
  return rc == -1 ? std::to_string(errno) : "ok";
}

/// The probe: one "check=outcome" line per attempt. Paths come from the environment the
/// test set before forking.
void probe(const SandboxState& state) {
  std::ostringstream out;
  const std::string dir = std::getenv("SANDBOX_TEST_DIR");
  auto line = [&out](const char* check, const std::string& result) {
    out << check << "=" << result << "\n";
  };
  line("landlock", std::to_string(state.landlock_abi));
  line("seccomp", state.seccomp ? "on" : "off");
  auto open_close = [](const std::string& path, int flags) {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC, 0600);
    if (fd >= 0) ::close(fd);
    return outcome(fd);
  };
  line("write_outside", open_close(dir + "/outside.txt", O_WRONLY | O_CREAT));
  line("read_outside", open_close(dir + "/secret.txt", O_RDONLY));
  line("write_cache", open_close(dir + "/cache/programs/probe.bin", O_WRONLY | O_CREAT));
  line("read_asset", open_close(dir + "/assets/model.txt", O_RDONLY));
  line("write_asset", open_close(dir + "/assets/model.txt", O_WRONLY));
  line("read_system", open_close("/etc/passwd", O_RDONLY));
  line("socket_inet", outcome(::socket(AF_INET, SOCK_STREAM, 0)));
  line("socket_unix", outcome(::socket(AF_UNIX, SOCK_STREAM, 0)));
  char* const argv[] = {const_cast<char*>("/bin/true"), nullptr};
  line("exec", outcome(::execve("/bin/true", argv, environ)));
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  if (child > 0) ::waitpid(child, nullptr, 0);
  line("fork", outcome(child));
  line("signal_parent", outcome(::kill(::getppid(), 0)));
  line("signal_self", outcome(::kill(::getpid(), 0)));
  line("ptrace", outcome(::ptrace(PTRACE_TRACEME, 0, nullptr, nullptr)));
  line("unshare", outcome(::unshare(CLONE_NEWUSER)));
  line("mount", outcome(::mount("none", "/tmp", "tmpfs", 0, nullptr)));
  char key = 'x';
  line("tiocsti", outcome(::ioctl(2, TIOCSTI, &key)));
  line("sigqueue", outcome(::syscall(SYS_rt_sigqueueinfo, ::getppid(), 0, nullptr)));
  bool ran = false;
  std::thread([&ran] { ran = true; }).join();
  line("thread", ran ? "ok" : "failed");
  const std::string text = out.str();
  if (::write(kProbeFd, text.data(), text.size()) < 0) ::_exit(90);
  ::close(kProbeFd);
}

/// Reads one line from `fd` (the worker's channel).
std::string read_line(int fd) {
  std::string line;
  char c = 0;
  while (::read(fd, &c, 1) == 1 && c != '\n') line.push_back(c);
  return line;
}

std::string read_bytes(int fd, std::size_t n) {
  std::string bytes(n, '\0');
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd, bytes.data() + got, n - got);
    if (r <= 0) break;
    got += static_cast<std::size_t>(r);
  }
  bytes.resize(got);
  return bytes;
}

class SandboxedWorker : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("shadepipe-sandbox-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "assets");
    std::ofstream(dir_ / "secret.txt") << "not for workers\n";
    std::ofstream(dir_ / "assets" / "model.txt") << "an asset\n";
    ::setenv("SANDBOX_TEST_DIR", dir_.c_str(), 1);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
};

TEST_F(SandboxedWorker, DeniesWhatRenderingDoesNotNeedAndStillRenders) {
  int channel[2], findings[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, channel), 0);
  ASSERT_EQ(::pipe2(findings, O_CLOEXEC), 0);
  WorkerConfig config;
  config.context.backend = Backend::egl_surfaceless;
  config.asset_root = (dir_ / "assets").string();
  config.renderer.shader_cache_dir = (dir_ / "cache" / "programs").string();
  config.frame = FrameLimits{std::size_t{1} << 20, UINT64_MAX};
  config.sandbox = SandboxMode::automatic;
  config.sandbox_probe = probe;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Only the worker's ends stay open, so that the test sees EOF where the worker is done.
    // (Through 101: the pair's own numbers may be 3 and 4.)
    ::dup2(findings[1], kProbeFd);
    ::dup2(channel[1], kProbeFd + 1);
    for (int fd : {findings[0], findings[1], channel[0], channel[1]}) ::close(fd);
    ::dup2(kProbeFd + 1, 3);
    ::close(kProbeFd + 1);
    ::_exit(run_worker(3, config));
  }
  ::close(channel[1]);
  ::close(findings[1]);

  const std::string hello_line = read_line(channel[0]);
  const auto hello = nlohmann::json::parse(hello_line, nullptr, false);
  ASSERT_TRUE(hello.is_object()) << hello_line;
  if (!hello.value("ok", false)) {
    ::close(channel[0]);
    ::waitpid(pid, nullptr, 0);
    if (shadepipe::testing::require_gl()) FAIL() << hello_line;
    GTEST_SKIP() << "no GL context: " << hello_line;
  }
  std::map<std::string, std::string> found;
  std::istringstream lines(read_bytes(findings[0], 1 << 16));
  for (std::string l; std::getline(lines, l);)
    found[l.substr(0, l.find('='))] = l.substr(l.find('=') + 1);
  ::close(findings[0]);

  const std::string eperm = std::to_string(EPERM), eacces = std::to_string(EACCES);
  EXPECT_EQ(found["seccomp"], "on");
  EXPECT_EQ(hello["sandbox"]["seccomp"], true);
  EXPECT_EQ(hello["sandbox"]["mode"], "auto");
  EXPECT_EQ(found["socket_inet"], eperm);
  EXPECT_EQ(found["socket_unix"], eperm);
  EXPECT_EQ(found["exec"], eperm);
  EXPECT_EQ(found["fork"], eperm);
  EXPECT_EQ(found["signal_parent"], eperm);
  EXPECT_EQ(found["signal_self"], "ok");
  EXPECT_EQ(found["ptrace"], eperm);
  EXPECT_EQ(found["unshare"], eperm);
  EXPECT_EQ(found["mount"], eperm);
  EXPECT_EQ(found["tiocsti"], eperm);
  EXPECT_EQ(found["sigqueue"], eperm);
  EXPECT_EQ(found["thread"], "ok");
  EXPECT_EQ(found["read_system"], "ok");
  EXPECT_EQ(found["read_asset"], "ok");
  EXPECT_EQ(found["write_cache"], "ok");
  if (landlock_abi_version() > 0) {
    const int applied = std::min(landlock_abi_version(), 3);  // file rights up to ABI 3
    EXPECT_EQ(found["landlock"], std::to_string(applied));
    EXPECT_EQ(hello["sandbox"]["landlock_abi"], applied);
    EXPECT_EQ(found["write_outside"], eacces);
    EXPECT_EQ(found["read_outside"], eacces);
    EXPECT_EQ(found["write_asset"], eacces);
    EXPECT_FALSE(fs::exists(dir_ / "outside.txt"));
  } else {
    std::printf("this kernel has no Landlock: the file-system checks are skipped\n");
  }

  // A render through the channel, inside the sandbox.
  const std::string request = R"({"width": 32, "height": 32})"
                              "\n";
  ASSERT_EQ(::write(channel[0], request.data(), request.size()),
            static_cast<ssize_t>(request.size()));
  EXPECT_EQ(nlohmann::json::parse(read_line(channel[0]))["kind"], "started");
  // Drawn; the encode stage sends the result (worker.hpp).
  EXPECT_EQ(nlohmann::json::parse(read_line(channel[0]))["kind"], "ready");
  const auto result = nlohmann::json::parse(read_line(channel[0]));
  ASSERT_EQ(result["ok"], true) << result.dump();
  ASSERT_EQ(result["blobs"].size(), 1u);
  const std::string png = read_bytes(channel[0], result["blobs"][0].get<std::size_t>());
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));

  ::close(channel[0]);  // the worker ends cleanly when its channel closes
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}

TEST(SandboxPaths, AWorkerReadsTheSystemAndItsAssetsAndWritesOnlyItsCaches) {
  const SandboxPaths p = worker_sandbox_paths("/srv/assets", {"/var/cache/sp", ""});
  EXPECT_NE(std::find(p.read.begin(), p.read.end(), "/usr"), p.read.end());
  EXPECT_NE(std::find(p.read.begin(), p.read.end(), "/srv/assets"), p.read.end());
  EXPECT_EQ(p.read_write, (std::vector<std::string>{"/dev/dri", "/var/cache/sp"}));
  EXPECT_EQ(std::find(p.read.begin(), p.read.end(), "/"), p.read.end());
}

}  // namespace
}  // namespace shadepipe::server
