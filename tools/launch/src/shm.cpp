#include "shm.hpp"

#include <dirent.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

namespace airs::launch {

namespace {

constexpr const char* kPrefix = "fastrtps_";  // Fast DDS 2.9's shared-memory domain name
constexpr const char* kLockSuffix = "_el";    // the exclusive lock of a segment or a port

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// (device, inode) of every file each pid holds an exclusive flock on.
std::map<std::pair<dev_t, ino_t>, pid_t> exclusive_flocks(const std::set<pid_t>& pids) {
  std::map<std::pair<dev_t, ino_t>, pid_t> out;
  std::ifstream in("/proc/locks");
  std::string line;
  // "1: FLOCK  ADVISORY  WRITE 1234 00:19:5678 0 EOF"; waiters have "->" after the number.
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string num, kind, mode, rw, where;
    long pid = 0;
    if (!(f >> num >> kind) || kind == "->" || kind != "FLOCK") continue;
    if (!(f >> mode >> rw >> pid >> where) || rw != "WRITE" || pids.count(static_cast<pid_t>(pid)) == 0) continue;
    unsigned major_no = 0, minor_no = 0;
    unsigned long long inode = 0;
    if (std::sscanf(where.c_str(), "%x:%x:%llu", &major_no, &minor_no, &inode) != 3) continue;
    out[{makedev(major_no, minor_no), static_cast<ino_t>(inode)}] = static_cast<pid_t>(pid);
  }
  return out;
}

// True if someone holds `path`'s lock (it cannot be taken now).
bool locked(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  ::close(fd);  // releases our lock, if we took it
  return held;
}

// A running process whose id has these low 16 bits (the pid a GUID prefix
// holds): with pid_max above 65536 another process may share them.
bool process_with_low_bits(unsigned pid16) {
  DIR* d = ::opendir("/proc");
  if (d == nullptr) return true;  // cannot tell: assume so
  bool found = false;
  while (const dirent* e = ::readdir(d)) {
    char* end = nullptr;
    const unsigned long p = std::strtoul(e->d_name, &end, 10);
    if (end != e->d_name && *end == '\0' && (p & 0xFFFFu) == pid16) {
      found = true;
      break;
    }
  }
  ::closedir(d);
  return found;
}

}  // namespace

std::optional<int> ParticipantIds::next() {
  if (next_ > max_) return std::nullopt;
  return next_++;
}

std::map<pid_t, std::vector<std::string>> owned_shm_names(const std::vector<pid_t>& pids, const std::string& dir) {
  std::map<pid_t, std::vector<std::string>> out;
  if (pids.empty()) return out;
  const auto locks = exclusive_flocks(std::set<pid_t>(pids.begin(), pids.end()));
  if (locks.empty()) return out;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return out;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.rfind(kPrefix, 0) != 0 || !ends_with(name, kLockSuffix)) continue;
    struct stat st {};
    if (::stat((dir + "/" + name).c_str(), &st) != 0) continue;
    const auto it = locks.find({st.st_dev, st.st_ino});
    if (it != locks.end()) out[it->second].push_back(name.substr(0, name.size() - std::char_traits<char>::length(kLockSuffix)));
  }
  ::closedir(d);
  for (auto& [pid, names] : out) std::sort(names.begin(), names.end());
  return out;
}

std::size_t remove_left_over(const std::vector<std::string>& names, const std::string& dir) {
  std::size_t removed = 0;
  for (const auto& name : names) {
    const std::string lock = dir + "/" + name + kLockSuffix;
    if (locked(lock)) continue;  // alive: someone took this name again
    for (const std::string& path : {dir + "/" + name, dir + "/sem." + name + "_mutex", lock}) {
      if (::unlink(path.c_str()) == 0) ++removed;
    }
  }
  return removed;
}

std::vector<std::string> default_port_names(int domain, int participant_id) {
  const int discovery = 7400 + 250 * domain + 10 + 2 * participant_id;
  return {std::string(kPrefix) + "port" + std::to_string(discovery), std::string(kPrefix) + "port" + std::to_string(discovery + 1)};
}

void ShmLedger::note(const std::vector<pid_t>& pids) {
  for (auto& [pid, names] : owned_shm_names(pids, dir_)) expect(pid, names);
}

void ShmLedger::expect(pid_t pid, const std::vector<std::string>& names) {
  auto& known = owned_[pid];
  for (const auto& n : names) {
    if (std::find(known.begin(), known.end(), n) == known.end()) known.push_back(n);
  }
}

std::size_t remove_data_sharing(pid_t pid, int participant_id, const std::string& dir) {
  // fast_datasharing_01.0f.<host>.<pid lo>.<pid hi>.<random>.<random>.<id, 4 bytes LE>_<entity>
  constexpr const char* kDataSharing = "fast_datasharing_";
  std::size_t removed = 0;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return 0;
  std::vector<std::string> doomed;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.rfind(kDataSharing, 0) != 0) continue;
    unsigned b[12];
    if (std::sscanf(name.c_str() + std::char_traits<char>::length(kDataSharing), "%2x.%2x.%2x.%2x.%2x.%2x.%2x.%2x.%2x.%2x.%2x.%2x_",
                    &b[0], &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &b[7], &b[8], &b[9], &b[10], &b[11]) != 12) {
      continue;
    }
    const unsigned pid16 = b[4] | (b[5] << 8);
    const unsigned id = b[8] | (b[9] << 8) | (b[10] << 16) | (b[11] << 24);
    if (pid16 == (static_cast<unsigned>(pid) & 0xFFFFu) && id == static_cast<unsigned>(participant_id)) doomed.push_back(name);
  }
  ::closedir(d);
  if (doomed.empty() || process_with_low_bits(static_cast<unsigned>(pid) & 0xFFFFu)) return 0;
  for (const auto& name : doomed) {
    if (::unlink((dir + "/" + name).c_str()) == 0) ++removed;
  }
  return removed;
}

std::size_t ShmLedger::release(pid_t pid, std::optional<int> participant_id) {
  std::size_t removed = 0;
  // Only once the process is gone (a pid still in use is someone's).
  if (participant_id && ::kill(pid, 0) != 0) removed += remove_data_sharing(pid, *participant_id, dir_);
  const auto it = owned_.find(pid);
  if (it == owned_.end()) return removed;
  removed += remove_left_over(it->second, dir_);
  released_.insert(released_.end(), it->second.begin(), it->second.end());
  owned_.erase(it);
  return removed;
}


std::size_t ShmLedger::release_all() {
  std::size_t removed = 0;
  while (!owned_.empty()) removed += release(owned_.begin()->first);
  std::sort(released_.begin(), released_.end());
  released_.erase(std::unique(released_.begin(), released_.end()), released_.end());
  return removed + remove_left_over(released_, dir_);
}

}  // namespace airs::launch
