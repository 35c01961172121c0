// Fast DDS 2.9 shared memory of the nodes a launcher starts.
//
// A participant's shared-memory transport owns files in /dev/shm: its segment
// (fastrtps_<uuid>) and a port per listening locator (fastrtps_port<N>), each
// with a lock file (<name>_el) it holds an exclusive flock on while it lives,
// and for a port a named mutex (sem.<name>_mutex). A participant killed with
// SIGKILL leaves them behind. Worse, a participant started later that gets the
// same port number takes the dead port for a zombie, removes its file and
// creates a new one, while every peer that had the old port open keeps writing
// into the old mapping (Fast DDS 2.9's zombie-port reset does not mark the old
// port bad, and a peer notices a dead listener only if it died waiting): the
// new participant never hears those peers over shared memory.
//
// And a killed participant never closes the peers' ports it wrote to, so their
// reference counts stay up and Fast DDS does not remove those ports either when
// their owners exit. Its writers' data-sharing segments
// (fast_datasharing_<writer GUID>, about 1.3 MB each here) stay too; a GUID
// prefix holds the low 16 bits of the process id and the participant id.
//
// So the launcher (1) gives every process it starts a participant id no
// earlier process of the run had (ParticipantIds), which fixes its ports, so a
// restarted node never reuses a dead node's port; and (2) notes which files
// each child (and its own participant) owns while it runs (from /proc/locks),
// removes those a child left when it has ended, and at the end of the run
// whatever is left of any of them (ShmLedger).
//
// Not thread-safe; Linux only.
#pragma once

#include <sys/types.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace airs::launch {

// Participant ids for the processes of one run: 1, 2, 3, ... up to `max`
// (0 is left to the launcher's own participant, which Fast DDS gives the
// lowest free id).
class ParticipantIds {
 public:
  explicit ParticipantIds(int max) : max_(max) {}
  // The next unused id, or nullopt once they have run out: that process then
  // gets Fast DDS's choice, as a node started by hand does.
  std::optional<int> next();

 private:
  int max_;
  int next_ = 1;
};

// The names (without directory) of the Fast DDS shared-memory objects each of
// `pids` owns now: those whose "<name>_el" lock in `dir` it holds (an
// exclusive flock, listed in /proc/locks). A pid that owns nothing is absent.
std::map<pid_t, std::vector<std::string>> owned_shm_names(const std::vector<pid_t>& pids,
                                                          const std::string& dir = "/dev/shm");

// The shared-memory port names of participant `participant_id` on `domain`
// under Fast DDS's default port mapping (RTPS: 7400 + 250 d + 10 + 2 p for
// discovery, one more for data), which the profiles keep: a node's ports
// before anyone could look at its locks.
std::vector<std::string> default_port_names(int domain, int participant_id);

// For each name whose lock nobody holds any more: removes <name>, <name>_el
// and sem.<name>_mutex from `dir`. Returns the number of files removed.
std::size_t remove_left_over(const std::vector<std::string>& names, const std::string& dir = "/dev/shm");

// Removes the data-sharing segments in `dir` of the writers of the participant
// with id `participant_id` in process `pid`, which has ended; nothing while a
// running process has the same low 16 bits of its id. Returns the number of
// files removed.
std::size_t remove_data_sharing(pid_t pid, int participant_id, const std::string& dir = "/dev/shm");

// What a launcher knows about its children's shared memory, by pid.
class ShmLedger {
 public:
  explicit ShmLedger(std::string dir = "/dev/shm") : dir_(std::move(dir)) {}
  // Adds what each of `pids` owns now (call while they run; one read of
  // /proc/locks and one listing of the directory for all of them).
  void note(const std::vector<pid_t>& pids);
  // Adds names `pid` will own (a node killed before note() saw it).
  void expect(pid_t pid, const std::vector<std::string>& names);
  // `pid` has ended: removes what it left (with `participant_id`, the
  // participant id it was given: also its data-sharing segments); returns the
  // number of files removed.
  std::size_t release(pid_t pid, std::optional<int> participant_id = std::nullopt);
  // Every child has ended: removes whatever is left of anything any of them
  // owned (a peer that still wrote to a dead node's port after its release
  // may have made that port's file again). Returns the number of files removed.
  std::size_t release_all();

 private:
  std::string dir_;
  std::map<pid_t, std::vector<std::string>> owned_;
  std::vector<std::string> released_;  // names of children that have ended
};

}  // namespace airs::launch
