// What the launcher shows and hears: the progress line on stderr, and the
// newest heartbeat state of every node.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

namespace airs::launch {

// The progress line and the log share stderr: a log line first clears an
// open \r line.
class Console {
 public:
  using Clock = std::chrono::steady_clock;
  explicit Console(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}
  void progress(const std::string& line, bool force = false) {
    if (quiet_) return;
    const double every = tty_ ? 1.0 : 5.0;
    if (!force && last_ != Clock::time_point{} && std::chrono::duration<double>(Clock::now() - last_).count() < every) return;
    last_ = Clock::now();
    if (tty_) {
      std::fprintf(stderr, "\r%s\x1b[K", line.c_str());
      open_ = true;
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
  }
  // The first line comes one period after this.
  void start() { last_ = Clock::now(); }
  void clear() {
    if (!open_) return;
    std::fprintf(stderr, "\n");
    open_ = false;
  }

 private:
  bool quiet_;
  bool tty_;
  bool open_ = false;
  Clock::time_point last_{};
};

// Newest heartbeat state per (node, actor) of this run, plus per node name
// for nodes that run once.
class HeartbeatTable {
 public:
  void on_heartbeat(const std::string& node, std::uint32_t actor, const std::string& state) {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& key : {Key{node, static_cast<long>(actor)}, Key{node, -1L}}) {
      Seen& s = seen_[key];
      s.state = state;
      if (state != "starting") s.ready = true;  // ready, running, done and failed all follow ready
      if (state == "failed" && !s.failed) {
        s.failed = true;
        s.failed_at = std::chrono::steady_clock::now();
      }
    }
  }
  struct Seen {
    std::string state;
    bool ready = false;
    bool failed = false;
    std::chrono::steady_clock::time_point failed_at{};  // when 'failed' was first heard
  };
  Seen get(const std::string& node, std::optional<int> actor) const {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = seen_.find(Key{node, actor ? static_cast<long>(*actor) : -1L});
    return it == seen_.end() ? Seen{} : it->second;
  }
  // Drops what was heard from (node, actor): a restarted node starts unheard.
  void forget(const std::string& node, std::optional<int> actor) {
    std::lock_guard<std::mutex> lock(mu_);
    seen_.erase(Key{node, actor ? static_cast<long>(*actor) : -1L});
    seen_.erase(Key{node, -1L});
  }
  // "learner_x (actor 0): ready, ..." for diagnostics.
  std::string heard() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::string out;
    for (const auto& [k, s] : seen_) {
      if (k.second < 0) continue;
      out += (out.empty() ? "" : ", ") + k.first + " (actor " + std::to_string(k.second) + "): " + s.state;
    }
    return out.empty() ? "no heartbeats of this run" : out;
  }

 private:
  using Key = std::pair<std::string, long>;
  mutable std::mutex mu_;
  std::map<Key, Seen> seen_;
};

}  // namespace airs::launch
