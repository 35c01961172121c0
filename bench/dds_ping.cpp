// Round trip of the service's own step over DDS with no simulator and no
// policy: a ping process writes ShortState samples of the configured size, a
// pong process (this binary, re-executed) answers each with a ShortAction at
// once, and the ping stamps the action in its reader listener. The floor under
// env_node's decision latency for the same transport, QoS and payload.
//
//   dds_ping --profiles launch/dds_profiles.xml --samples 10000
//   dds_ping --ues 2 --ap-antennas 4 --airs-elements 16   # a 0.6 kB state
//   dds_ping --pipes     # the operating system's floor: the same bytes over two pipes, no DDS
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "airs/dds/node.hpp"
#include "airs/dds/runtime.hpp"
#include "airs_mecPubSubTypes.h"

namespace {

struct Options {
  std::string role = "ping";
  bool pipes = false;
  std::string profiles = "launch/dds_profiles.xml";
  std::string participant_profile = "airs_participant";
  std::string reader_profile = airs::dds::kStepReaderProfile;  // of both readers; writers are airs_reliable
  int domain = 38;
  int samples = 10000;
  int warmup = 200;
  int ues = 3, ap_antennas = 12, airs_elements = 128;
};

using StateWriter = airs::dds::Writer<airs::msg::ShortState, airs::msg::ShortStatePubSubType>;
using StateReader = airs::dds::Reader<airs::msg::ShortState, airs::msg::ShortStatePubSubType>;
using ActionWriter = airs::dds::Writer<airs::msg::ShortAction, airs::msg::ShortActionPubSubType>;
using ActionReader = airs::dds::Reader<airs::msg::ShortAction, airs::msg::ShortActionPubSubType>;

airs::dds::ParticipantOptions participant_options(const Options& o, const std::string& name) {
  airs::dds::ParticipantOptions p;
  p.domain_id = o.domain;
  p.profiles_file = o.profiles;
  p.participant_profile = o.participant_profile;
  p.name = name;
  return p;
}

int pong(const Options& o) {
  airs::dds::Participant part(participant_options(o, "dds_ping_pong"));
  ActionWriter w(part, airs::dds::Channel::kData, airs::dds::kShortActionTopic, airs::dds::kReliableProfile);
  airs::msg::ShortAction a;
  a.offload_ratio().assign(o.ues, 0.5);
  a.airs_phase().assign(o.airs_elements, 0.0);
  StateReader r(part, airs::dds::Channel::kData, airs::dds::kShortStateTopic, o.reader_profile,
                [&](airs::msg::ShortState& s, const eprosima::fastdds::dds::SampleInfo&) {
                  a.header(s.header());
                  a.state_seq(s.header().seq());
                  w.write(a);
                });
  airs::dds::install_shutdown_handlers();
  while (!airs::dds::shutdown_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return 0;
}

// The pong process; killed and reaped when the ping returns or throws.
class Pong {
 public:
  explicit Pong(const Options& o) {
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlives the ping
      const std::string d = std::to_string(o.domain), k = std::to_string(o.ues), n = std::to_string(o.airs_elements);
      execl("/proc/self/exe", "dds_ping", "--role", "pong", "--profiles", o.profiles.c_str(), "--participant-profile",
            o.participant_profile.c_str(), "--reader-profile", o.reader_profile.c_str(), "--domain", d.c_str(), "--ues",
            k.c_str(), "--airs-elements", n.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~Pong() {
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
  }
  Pong(const Pong&) = delete;
  Pong& operator=(const Pong&) = delete;

 private:
  pid_t pid_ = -1;
};

// Prints "dds_ping: <what>, state <kB> kB, <n> round trips: p50 .. us, p90 ..,
// p99 .., max ..<tail>" for the round trips `us` (microseconds; sorted here).
void print_round_trips(const std::string& what, std::size_t state_bytes, std::vector<double>& us, const std::string& tail) {
  std::sort(us.begin(), us.end());
  auto q = [&](double p) { return us[static_cast<std::size_t>(p * static_cast<double>(us.size() - 1))]; };
  std::printf("dds_ping: %s, state %.1f kB, %zu round trips: p50 %.1f us, p90 %.1f, p99 %.1f, max %.1f%s\n", what.c_str(),
              static_cast<double>(state_bytes) / 1e3, us.size(), q(0.5), q(0.9), q(0.99), us.back(), tail.c_str());
}

int ping(const Options& o) {
  const Pong pong_process(o);
  airs::dds::Participant part(participant_options(o, "dds_ping_ping"));
  StateWriter w(part, airs::dds::Channel::kData, airs::dds::kShortStateTopic, airs::dds::kReliableProfile);
  airs::dds::BlockingQueue<std::uint64_t> answers;
  ActionReader r(part, airs::dds::Channel::kData, airs::dds::kShortActionTopic, o.reader_profile,
                 [&](airs::msg::ShortAction& a, const eprosima::fastdds::dds::SampleInfo&) {
                   const std::uint64_t t = airs::dds::now_ns();
                   answers.push(t - a.header().stamp_ns());
                 });
  if (!airs::dds::wait_until([&] { return w.matched() >= 1 && r.matched() >= 1; }, std::chrono::seconds(20))) {
    std::fprintf(stderr, "dds_ping: the pong process was not discovered within 20 s\n");
    return 1;
  }
  airs::msg::ShortState s;
  s.num_ues(o.ues);
  s.ap_antennas(o.ap_antennas);
  s.airs_elements(o.airs_elements);
  s.workload_bits().assign(o.ues, 1e6);
  s.prev_rate_bps().assign(o.ues, 1e7);
  s.h_as().assign(2 * o.airs_elements * o.ap_antennas, 0.25F);
  s.h_ua().assign(2 * o.airs_elements * o.ues, 0.25F);
  std::vector<double> us;
  us.reserve(o.samples);
  // Until the pong's writer has matched our reader too, an answer can be
  // lost (volatile): the first answer is waited for with resends.
  std::uint64_t seq = 0;
  bool answered = false;
  for (int attempt = 0; attempt < 100 && !answered; ++attempt) {
    s.header(airs::dds::make_header(1, 0, 0, 0, 0, ++seq));
    w.write(s);
    answered = answers.pop(std::chrono::milliseconds(100)).has_value();
  }
  if (!answered) {
    std::fprintf(stderr, "dds_ping: no answer from the pong process within 10 s\n");
    return 1;
  }
  while (answers.pop(std::chrono::milliseconds(200))) {
  }  // late answers to the resends
  // The readers may be best-effort: a sample or its answer lost on the way
  // is written again (a new stamp) after 200 ms, and counted.
  int lost = 0;
  for (int i = 0; i < o.warmup + o.samples; ++i) {
    std::optional<std::uint64_t> rtt;
    for (int attempt = 0; attempt < 25 && !rtt; ++attempt) {
      if (attempt > 0) ++lost;
      s.header(airs::dds::make_header(1, 0, 0, 0, 0, ++seq));  // stamps now_ns()
      w.write(s);
      rtt = answers.pop(std::chrono::milliseconds(200));
    }
    if (!rtt) {
      std::fprintf(stderr, "dds_ping: no answer to sample %d within 5 s\n", i);
      return 1;
    }
    if (i >= o.warmup) us.push_back(static_cast<double>(*rtt) / 1e3);
  }
  print_round_trips(o.participant_profile + ", " + o.reader_profile + " readers",
                    4 * (s.h_as().size() + s.h_ua().size()) + 8 * (2 * o.ues), us, "; " + std::to_string(lost) + " written again");
  return 0;
}

// Reads exactly n bytes; false at end of file or on error.
bool read_all(int fd, char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t r = read(fd, p, n);
    if (r <= 0) {
      if (r < 0 && errno == EINTR) continue;
      return false;
    }
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t r = write(fd, p, n);
    if (r < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

// What any two processes on this host pay for one exchange: a forked child
// reads a state's worth of bytes from one pipe and answers an action's worth
// on another, with no serialisation, no middleware and no policy; each
// direction wakes a sleeping process once, as a DDS sample does.
int pipe_floor(const Options& o) {
  const std::size_t state_bytes = 4 * (2 * o.airs_elements * o.ap_antennas + 2 * o.airs_elements * o.ues) + 8 * (2 * o.ues) + 64;
  const std::size_t action_bytes = 4 * (o.ues + o.airs_elements) + 64;
  int down[2], up[2];
  if (pipe(down) != 0 || pipe(up) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    close(down[1]);
    close(up[0]);
    std::vector<char> in(state_bytes), out(action_bytes, 0);
    while (read_all(down[0], in.data(), in.size())) {
      std::copy(in.begin(), in.begin() + 8, out.begin());  // the stamp goes back
      if (!write_all(up[1], out.data(), out.size())) break;
    }
    _exit(0);
  }
  close(down[0]);
  close(up[1]);
  std::vector<char> state(state_bytes, 1), answer(action_bytes);
  std::vector<double> us;
  us.reserve(o.samples);
  bool ok = true;
  for (int i = 0; i < o.warmup + o.samples && ok; ++i) {
    const std::uint64_t t0 = airs::dds::now_ns();
    std::memcpy(state.data(), &t0, sizeof t0);
    ok = write_all(down[1], state.data(), state.size()) && read_all(up[0], answer.data(), answer.size());
    std::uint64_t back = 0;
    std::memcpy(&back, answer.data(), sizeof back);
    ok = ok && back == t0;
    if (ok && i >= o.warmup) us.push_back(static_cast<double>(airs::dds::now_ns() - t0) / 1e3);
  }
  close(down[1]);
  close(up[0]);
  waitpid(pid, nullptr, 0);
  if (!ok) {
    std::fprintf(stderr, "dds_ping: the pipe exchange failed\n");
    return 1;
  }
  print_round_trips("pipes", state_bytes, us, "");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Round trip of a ShortState -> ShortAction exchange over DDS, with no simulator and no policy"};
  app.add_option("--role", o.role, "ping (measures; starts the pong itself) or pong")->check(CLI::IsMember({"ping", "pong"}));
  app.add_flag("--pipes", o.pipes, "no DDS: the same bytes between two processes over two pipes (the OS floor)");
  app.add_option("--profiles", o.profiles, "Fast DDS XML profiles")->check(CLI::ExistingFile);
  app.add_option("--participant-profile", o.participant_profile, "participant profile in that file");
  app.add_option("--reader-profile", o.reader_profile,
                 "data_reader profile of both readers (airs_step, as the service's; airs_reliable for reliable readers)");
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--samples", o.samples, "measured round trips")->check(CLI::PositiveNumber);
  app.add_option("--warmup", o.warmup, "round trips before measuring")->check(CLI::NonNegativeNumber);
  app.add_option("--ues", o.ues, "K")->check(CLI::PositiveNumber);
  app.add_option("--ap-antennas", o.ap_antennas, "M")->check(CLI::PositiveNumber);
  app.add_option("--airs-elements", o.airs_elements, "N_A")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    if (o.pipes) return pipe_floor(o);
    return o.role == "pong" ? pong(o) : ping(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_ping: %s\n", e.what());
    return 1;
  }
}
