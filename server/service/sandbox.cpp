#include "service/sandbox.hpp"

#include <fcntl.h>
#include <linux/landlock.h>
#include <sched.h>
#include <seccomp.h>
#include <sys/ioctl.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>

#include <shadepipe/image_codec.hpp>

#include "service/listener.hpp"  // UniqueFd

namespace shadepipe::server {

namespace {

// Landlock's file-system rights by ABI version (linux/landlock.h may predate the later ones).
constexpr std::uint64_t kFsAbi1 = (std::uint64_t{1} << 13) - 1;  // EXECUTE .. MAKE_SYM
constexpr std::uint64_t kFsRefer = std::uint64_t{1} << 13;       // ABI 2
constexpr std::uint64_t kFsTruncate = std::uint64_t{1} << 14;    // ABI 3

constexpr std::uint64_t kRead =
    LANDLOCK_ACCESS_FS_EXECUTE | LANDLOCK_ACCESS_FS_READ_FILE | LANDLOCK_ACCESS_FS_READ_DIR;

/// The rights this ABI version knows: what the ruleset handles (denies unless a rule
/// grants it).
std::uint64_t handled_rights(int abi) {
  std::uint64_t rights = kFsAbi1;
  if (abi >= 2) rights |= kFsRefer;
  if (abi >= 3) rights |= kFsTruncate;
  return rights;
}

/// The ruleset attribute of ABI 1, which every later ABI accepts: the file-system rights
/// only (network rules, ABI 4, are not needed: the seccomp filter refuses new sockets).
struct RulesetAttr {
  std::uint64_t handled_access_fs;
};

struct PathBeneathAttr {
  std::uint64_t allowed_access;
  std::int32_t parent_fd;
} __attribute__((packed));

/// Adds a rule granting `rights` beneath `path`; a path that does not exist is skipped
/// (a system without /lib64, say). Files get only the rights that apply to files.
Status add_path_rule(int ruleset, const std::string& path, std::uint64_t rights) {
  UniqueFd fd(::open(path.c_str(), O_PATH | O_CLOEXEC));
  if (fd.get() < 0) return Ok{};
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return Ok{};
  if (!S_ISDIR(st.st_mode))
    rights &= LANDLOCK_ACCESS_FS_EXECUTE | LANDLOCK_ACCESS_FS_READ_FILE |
              LANDLOCK_ACCESS_FS_WRITE_FILE | kFsTruncate;
  PathBeneathAttr rule{rights, fd.get()};
  if (::syscall(SYS_landlock_add_rule, ruleset, LANDLOCK_RULE_PATH_BENEATH, &rule, 0) != 0)
    return make_error(ErrorCode::internal, "the worker sandbox cannot add a Landlock rule for " +
                                               path + ": " + std::strerror(errno));
  return Ok{};
}

/// A filter context released on scope exit.
struct SeccompRelease {
  void operator()(scmp_filter_ctx ctx) const { seccomp_release(ctx); }
};

/// The calls a render worker never needs, refused with EPERM: running programs, making
/// processes (threads are clone calls with CLONE_THREAD, below) or sockets, reaching into
/// other processes, changing mounts, namespaces or the root, loading kernel code, and the
/// kernel interfaces a sandbox escape goes through first.
constexpr std::array kDenied{"execve",
                             "execveat",
                             "fork",
                             "vfork",
                             "socket",
                             "socketpair",
                             "ptrace",
                             "process_vm_readv",
                             "process_vm_writev",
                             "pidfd_open",
                             "pidfd_getfd",
                             "pidfd_send_signal",
                             "mount",
                             "umount2",
                             "pivot_root",
                             "chroot",
                             "unshare",
                             "setns",
                             "move_mount",
                             "open_tree",
                             "fsopen",
                             "fsmount",
                             "fsconfig",
                             "fspick",
                             "mount_setattr",
                             "kexec_load",
                             "kexec_file_load",
                             "init_module",
                             "finit_module",
                             "delete_module",
                             "bpf",
                             "perf_event_open",
                             "keyctl",
                             "add_key",
                             "request_key",
                             "reboot",
                             "swapon",
                             "swapoff",
                             "acct",
                             "settimeofday",
                             "clock_settime",
                             "clock_adjtime",
                             "adjtimex",
                             "syslog",
                             "quotactl",
                             "userfaultfd",
                             "io_uring_setup",
                             "io_uring_enter",
                             "io_uring_register",
                             "name_to_handle_at",
                             "open_by_handle_at",
                             "iopl",
                             "ioperm",
                             "tkill"};

/// Namespace flags of clone(): refused even with CLONE_THREAD.
constexpr std::array<std::uint64_t, 7> kCloneNamespaces{CLONE_NEWNS,    CLONE_NEWUTS, CLONE_NEWIPC,
                                                        CLONE_NEWUSER,  CLONE_NEWPID, CLONE_NEWNET,
                                                        CLONE_NEWCGROUP};

/// One comparison of a rule: argument `arg` `op` `a` (MASKED_EQ: (arg & a) == b). libseccomp's
/// SCMP_A0.. macros are C compound literals, which C++ does not have.
scmp_arg_cmp arg_is(unsigned arg, scmp_compare op, scmp_datum_t a, scmp_datum_t b = 0) {
  scmp_arg_cmp c{};
  c.arg = arg;
  c.op = op;
  c.datum_a = a;
  c.datum_b = b;
  return c;
}

/// Adds `action` for call `nr` when `cmp` holds.
int rule_when(scmp_filter_ctx ctx, std::uint32_t action, int nr, const scmp_arg_cmp& cmp) {
  return seccomp_rule_add_array(ctx, action, nr, 1, &cmp);
}

Error seccomp_error(const char* what, int rc) {
  return make_error(ErrorCode::internal,
                    std::string("the worker sandbox cannot ") + what + ": " + std::strerror(-rc));
}

}  // namespace

const char* to_string(SandboxMode mode) {
  return mode == SandboxMode::off ? "off" : "auto";
}

int landlock_abi_version() {
  const long v =
      ::syscall(SYS_landlock_create_ruleset, nullptr, 0, LANDLOCK_CREATE_RULESET_VERSION);
  return v > 0 ? static_cast<int>(v) : 0;
}

Result<SandboxState> confine_file_system(const SandboxPaths& paths) {
  SandboxState state;
  if (::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0)
    return make_error(ErrorCode::internal, std::string("the worker sandbox cannot set "
                                                       "no_new_privs: ") +
                                               std::strerror(errno));
  state.no_new_privs = true;
  const int abi = landlock_abi_version();
  if (abi == 0) {
    state.landlock_unavailable =
        errno == EOPNOTSUPP ? "Landlock is disabled in this kernel" : "this kernel has no Landlock";
    return state;
  }
  const std::uint64_t handled = handled_rights(abi);
  RulesetAttr attr{handled};
  UniqueFd ruleset(static_cast<int>(
      ::syscall(SYS_landlock_create_ruleset, &attr, sizeof attr, std::uint32_t{0})));
  if (ruleset.get() < 0)
    return make_error(ErrorCode::internal,
                      std::string("the worker sandbox cannot create a Landlock ruleset: ") +
                          std::strerror(errno));
  for (const std::string& p : paths.read)
    if (auto s = add_path_rule(ruleset.get(), p, kRead & handled); !s) return s.error();
  for (const std::string& p : paths.read_write)
    if (auto s = add_path_rule(ruleset.get(), p, handled); !s) return s.error();
  if (::syscall(SYS_landlock_restrict_self, ruleset.get(), std::uint32_t{0}) != 0)
    return make_error(ErrorCode::internal,
                      std::string("the worker sandbox cannot enter its Landlock domain: ") +
                          std::strerror(errno));
  // The highest ABI whose rights are applied (file rights up to ABI 3), not the kernel's.
  state.landlock_abi = std::min(abi, 3);
  return state;
}

Status install_syscall_filter(SandboxState& state) {
  std::unique_ptr<void, SeccompRelease> ctx(seccomp_init(SCMP_ACT_ALLOW));
  if (!ctx) return make_error(ErrorCode::internal, "the worker sandbox cannot start a filter");
  const std::uint32_t deny = SCMP_ACT_ERRNO(EPERM);
  for (const char* name : kDenied) {
    const int nr = seccomp_syscall_resolve_name(name);
    if (nr == __NR_SCMP_ERROR) continue;  // not a call of this architecture
    if (int rc = seccomp_rule_add(ctx.get(), deny, nr, 0); rc != 0)
      return seccomp_error("refuse a system call", rc);
  }
  // clone: a thread (CLONE_THREAD) yes, a process or a namespace no. clone3 hides its
  // flags in memory a filter cannot read: ENOSYS sends glibc back to clone.
  int rc =
      rule_when(ctx.get(), deny, SCMP_SYS(clone), arg_is(0, SCMP_CMP_MASKED_EQ, CLONE_THREAD, 0));
  for (std::uint64_t flag : kCloneNamespaces)
    if (rc == 0)
      rc = rule_when(ctx.get(), deny, SCMP_SYS(clone), arg_is(0, SCMP_CMP_MASKED_EQ, flag, flag));
  if (rc == 0) rc = seccomp_rule_add(ctx.get(), SCMP_ACT_ERRNO(ENOSYS), SCMP_SYS(clone3), 0);
  // Signals to this process only (abort() and raise() send them to itself).
  const auto self = static_cast<scmp_datum_t>(::getpid());
  for (const int nr :
       {SCMP_SYS(kill), SCMP_SYS(tgkill), SCMP_SYS(rt_sigqueueinfo), SCMP_SYS(rt_tgsigqueueinfo)})
    if (rc == 0) rc = rule_when(ctx.get(), deny, nr, arg_is(0, SCMP_CMP_NE, self));
  // No keystrokes pushed into a terminal the worker still shares with whoever started the
  // service (its stderr), and no console control.
  for (const scmp_datum_t request : {scmp_datum_t{TIOCSTI}, scmp_datum_t{TIOCLINUX}})
    if (rc == 0)
      rc = rule_when(ctx.get(), deny, SCMP_SYS(ioctl),
                     arg_is(1, SCMP_CMP_MASKED_EQ, 0xffffffffu, request));
  if (rc != 0) return seccomp_error("restrict clone, signals and terminals", rc);
  // Every thread at once: llvmpipe's rasteriser threads already exist.
  if (rc = seccomp_attr_set(ctx.get(), SCMP_FLTATR_CTL_TSYNC, 1); rc != 0)
    return seccomp_error("filter every thread", rc);
  if (rc = seccomp_load(ctx.get()); rc != 0) return seccomp_error("load its filter", rc);
  state.seccomp = true;
  return Ok{};
}

SandboxPaths worker_sandbox_paths(const std::string& asset_root,
                                  const std::vector<std::string>& cache_dirs) {
  SandboxPaths paths;
  // The driver's libraries, data and configuration (drirc, ld.so.cache, locales), what
  // it learns about the machine, and the device nodes it opens.
  paths.read = {"/usr", "/lib", "/lib64", "/lib32", "/etc", "/proc", "/sys", "/dev"};
  if (!asset_root.empty()) paths.read.push_back(asset_root);
  // The OpenImageIO module, dlopen()ed after the sandbox by the first request for EXR, TIFF
  // or JPEG: installed it is under /usr already, in a build tree it is not.
  if (std::string codec = image_codec_directory(); !codec.empty()) paths.read.push_back(codec);
  // A GPU's render nodes are opened read-write (for a context made after the sandbox:
  // the compatibility profile's, on first use).
  paths.read_write = {"/dev/dri"};
  for (const std::string& dir : cache_dirs)
    if (!dir.empty()) paths.read_write.push_back(dir);
  return paths;
}

nlohmann::ordered_json sandbox_support_json() {
  const int abi = landlock_abi_version();
  nlohmann::ordered_json j = {
      {"serve_default", "auto"}, {"seccomp", true}, {"landlock_abi", std::min(abi, 3)}};
  if (abi == 0) j["landlock"] = "this kernel has no Landlock, or it is disabled";
  return j;
}

nlohmann::ordered_json to_json(SandboxMode mode, const SandboxState& state) {
  nlohmann::ordered_json j = {{"mode", to_string(mode)},
                              {"no_new_privs", state.no_new_privs},
                              {"seccomp", state.seccomp},
                              {"landlock_abi", state.landlock_abi}};
  if (!state.landlock_unavailable.empty()) j["landlock"] = state.landlock_unavailable;
  return j;
}

}  // namespace shadepipe::server
