#include "process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <stdexcept>
#include <thread>

namespace airs::launch {

std::string ExitStatus::describe() const {
  if (exited) return "exit code " + std::to_string(code);
  const char* what = strsignal(signal);
  return "signal " + std::to_string(signal) + (what != nullptr ? std::string(" (") + what + ")" : std::string());
}

std::string Child::label() const { return actor ? name + " (actor " + std::to_string(*actor) + ")" : name; }

std::string Child::ended_how() const { return killed_because.empty() ? status.describe() : killed_because; }

void spawn(Child& c) {
  if (c.argv.empty()) throw std::runtime_error(c.label() + ": empty command");
  // Everything the child needs is prepared before fork: after it, only
  // async-signal-safe calls (the launcher has DDS threads).
  std::vector<char*> argv;
  for (auto& a : c.argv) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_strings = c.env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string key = entry.substr(0, entry.find('=') + 1);
    if (std::none_of(c.env.begin(), c.env.end(), [&](const std::string& x) { return x.rfind(key, 0) == 0; })) {
      env_strings.push_back(entry);
    }
  }
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  const int log_fd = ::open(c.log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log_fd < 0) throw std::runtime_error(c.label() + ": cannot open " + c.log.string() + ": " + std::strerror(errno));
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  int pipe_fd[2];
  if (null_fd < 0 || ::pipe2(pipe_fd, O_CLOEXEC) != 0) {
    ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    throw std::runtime_error(c.label() + ": cannot create pipe: " + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    for (int fd : {log_fd, null_fd, pipe_fd[0], pipe_fd[1]}) ::close(fd);
    throw std::runtime_error(c.label() + ": fork failed: " + std::strerror(err));
  }
  if (pid == 0) {
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);  // the launcher died before prctl
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::dup2(null_fd, STDIN_FILENO);
    ::dup2(log_fd, STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    // Nothing else of the launcher's survives exec: Fast DDS's sockets are
    // not close-on-exec, and without this every node held the launcher's
    // discovery and data ports open.
    ::close_range(3, ~0U, CLOSE_RANGE_CLOEXEC);
    // `nice` is added to the launcher's own niceness, as nice(1) does. Threads
    // inherit the niceness of the thread that creates them: set before exec,
    // it holds for every thread of the node.
    if (c.nice != 0 && ::setpriority(PRIO_PROCESS, 0, std::min(19, ::getpriority(PRIO_PROCESS, 0) + c.nice)) != 0) {
      const int err = errno;
      ssize_t ignored = ::write(pipe_fd[1], &err, sizeof err);
      (void)ignored;
      ::_exit(127);
    }
    ::execve(argv[0], argv.data(), envp.data());
    const int err = errno;
    ssize_t ignored = ::write(pipe_fd[1], &err, sizeof err);
    (void)ignored;
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here: no race with an early signal_child()
  for (int fd : {log_fd, null_fd, pipe_fd[1]}) ::close(fd);
  int err = 0;
  ssize_t n;
  do {
    n = ::read(pipe_fd[0], &err, sizeof err);
  } while (n < 0 && errno == EINTR);
  ::close(pipe_fd[0]);
  c.pid = pid;
  c.running = true;
  if (n == static_cast<ssize_t>(sizeof err)) {
    int status = 0;
    struct rusage ru {};
    ::wait4(pid, &status, 0, &ru);
    c.running = false;
    c.status = ExitStatus{true, 127, 0};
    throw std::runtime_error(c.label() + ": cannot execute " + c.argv[0] + ": " + std::strerror(err));
  }
}

namespace {

// The first executable `name` in a folder of PATH, or empty.
std::string find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t colon = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, colon - start);
    if (!dir.empty()) {
      const std::string candidate = dir + "/" + name;
      if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
    start = colon + 1;
  }
  return {};
}

}  // namespace

std::string dump_stacks(const Child& c, const std::filesystem::path& out, double timeout_s) {
  if (!c.running) return "no stacks (it had exited)";
  const std::string gdb = find_on_path("gdb");
  if (gdb.empty()) return "no stacks (gdb is not on PATH)";
  Child g;
  g.name = "gdb";
  g.argv = {gdb, "-nx", "-batch", "-p", std::to_string(c.pid), "-ex", "thread apply all bt"};
  g.log = out;
  try {
    spawn(g);
  } catch (const std::exception& e) {
    return std::string("no stacks (") + e.what() + ")";
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  while (!reap(g) && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (g.running) {
    signal_child(g, SIGKILL);
    while (!reap(g)) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return "stacks in " + out.string() + " (gdb did not finish within " + std::to_string(static_cast<int>(timeout_s)) +
           " s)";
  }
  return "stacks in " + out.string() + (g.status.ok() ? "" : " (gdb: " + g.status.describe() + ")");
}

bool reap(Child& c) {
  if (!c.running) return false;
  int status = 0;
  struct rusage ru {};
  pid_t r;
  do {
    r = ::wait4(c.pid, &status, WNOHANG, &ru);
  } while (r < 0 && errno == EINTR);
  if (r != c.pid) return false;
  c.running = false;
  c.exited_at = std::chrono::steady_clock::now();
  c.peak_rss_kb = std::max(c.peak_rss_kb, static_cast<long>(ru.ru_maxrss));  // kB on Linux; the largest over restarts
  if (WIFEXITED(status)) {
    c.status = ExitStatus{true, WEXITSTATUS(status), 0};
  } else {
    c.status = ExitStatus{false, 0, WIFSIGNALED(status) ? WTERMSIG(status) : 0};
  }
  // Anything the node left behind in its group goes with it.
  ::kill(-c.pid, SIGKILL);
  return true;
}

void signal_child(Child& c, int sig) {
  if (!c.running) return;
  if (sig == SIGTERM) c.signalled_term = true;
  if (sig == SIGKILL) c.signalled_kill = true;
  ::kill(-c.pid, sig);
  ::kill(c.pid, sig);
}

std::vector<std::string> tail_lines(const std::filesystem::path& file, std::size_t lines) {
  std::ifstream in(file);
  std::deque<std::string> last;
  std::string line;
  while (std::getline(in, line)) {
    last.push_back(line);
    if (last.size() > lines) last.pop_front();
  }
  return {last.begin(), last.end()};
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+") == std::string::npos) {
    return s;
  }
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

namespace {
std::atomic<int> g_stop_signals{0};
std::atomic<int> g_last_stop_signal{0};
extern "C" void airs_on_stop_signal(int s) {
  g_last_stop_signal.store(s);
  g_stop_signals.fetch_add(1);
}
}  // namespace

void count_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = airs_on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

int stop_signals() { return g_stop_signals.load(); }
int last_stop_signal() { return g_last_stop_signal.load(); }

std::filesystem::path build_root_of_self() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return std::filesystem::current_path();
  return self.parent_path().parent_path().parent_path();
}

}  // namespace airs::launch
