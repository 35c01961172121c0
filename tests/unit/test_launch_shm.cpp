// The launcher's shared-memory hygiene (tools/launch/src/shm.cpp): which Fast
// DDS files a process owns (the "<name>_el" locks it holds, from /proc/locks),
// removal of what a dead process left and never of what a live one holds, and
// participant ids that are never handed out twice. Files in a temporary
// directory; no DDS.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "shm.hpp"

namespace {

namespace fs = std::filesystem;
using airs::launch::owned_shm_names;
using airs::launch::remove_left_over;

class LaunchShm : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("airs_launch_shm_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void touch(const std::string& name) { std::ofstream(dir_ / name) << "x"; }
  // Opens and flocks dir/name exclusively, as Fast DDS does; returns the fd.
  int lock(const std::string& name) {
    touch(name);
    const int fd = ::open((dir_ / name).c_str(), O_RDONLY);
    EXPECT_GE(fd, 0);
    EXPECT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    return fd;
  }
  bool exists(const std::string& name) const { return fs::exists(dir_ / name); }
  fs::path dir_;
};

TEST_F(LaunchShm, OwnedNamesAreTheExclusiveLocksHeld) {
  const int seg = lock("fastrtps_0123456789abcdef_el");
  const int port = lock("fastrtps_port7411_el");
  touch("fastrtps_port7413_el");  // nobody holds it
  touch("other_el");              // not Fast DDS's
  const auto owned = owned_shm_names({::getpid()}, dir_.string());
  ASSERT_EQ(owned.size(), 1u);
  EXPECT_EQ(owned.at(::getpid()), (std::vector<std::string>{"fastrtps_0123456789abcdef", "fastrtps_port7411"}));
  EXPECT_TRUE(owned_shm_names({::getpid() + 100000}, dir_.string()).empty());
  ::close(seg);
  ::close(port);
}

TEST_F(LaunchShm, RemovesWhatADeadOwnerLeftAndNothingHeld) {
  for (const char* f : {"fastrtps_port7411", "fastrtps_port7411_el", "sem.fastrtps_port7411_mutex", "fastrtps_abc",
                        "fastrtps_abc_el"}) {
    touch(f);
  }
  const int held = lock("fastrtps_port7415_el");
  touch("fastrtps_port7415");
  EXPECT_EQ(remove_left_over({"fastrtps_port7411", "fastrtps_abc", "fastrtps_port7415"}, dir_.string()), 5u);
  for (const char* gone : {"fastrtps_port7411", "fastrtps_port7411_el", "sem.fastrtps_port7411_mutex", "fastrtps_abc",
                           "fastrtps_abc_el"}) {
    EXPECT_FALSE(exists(gone)) << gone;
  }
  EXPECT_TRUE(exists("fastrtps_port7415")) << "a port whose lock is held is someone's";
  EXPECT_TRUE(exists("fastrtps_port7415_el"));
  ::close(held);
}

TEST_F(LaunchShm, LedgerReleasesAChildsFilesWhenItHasEnded) {
  // A child takes two locks and dies without releasing them (as SIGKILL leaves them).
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    for (const char* f : {"fastrtps_seg1_el", "fastrtps_port7421_el"}) {
      std::ofstream(dir_ / f) << "x";
      const int fd = ::open((dir_ / f).c_str(), O_RDONLY);
      if (fd < 0 || ::flock(fd, LOCK_EX | LOCK_NB) != 0) ::_exit(3);
    }
    std::ofstream(dir_ / "fastrtps_port7421") << "x";
    if (::write(ready[1], "r", 1) != 1) ::_exit(4);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  airs::launch::ShmLedger ledger(dir_.string());
  ledger.note({pid});
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_EQ(ledger.release(pid), 3u);
  EXPECT_FALSE(exists("fastrtps_port7421"));
  EXPECT_FALSE(exists("fastrtps_seg1_el"));
  // A peer writes to the dead port after the release and makes its file again: the final sweep removes it.
  touch("fastrtps_port7421");
  EXPECT_EQ(ledger.release_all(), 1u);
  EXPECT_FALSE(exists("fastrtps_port7421"));
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST_F(LaunchShm, RemovesTheDataSharingSegmentsOfADeadParticipant) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) ::_exit(0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  // GUID prefix: vendor, host, pid (16 bits, little endian), 2 random bytes, participant id (32 bits, LE).
  const auto name = [&](unsigned pid16, unsigned id, const char* entity) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "fast_datasharing_01.0f.78.fd.%02x.%02x.4b.8f.%02x.%02x.00.00_%s", pid16 & 0xFFu,
                  (pid16 >> 8) & 0xFFu, id & 0xFFu, (id >> 8) & 0xFFu, entity);
    return std::string(buf);
  };
  const unsigned p16 = static_cast<unsigned>(pid) & 0xFFFFu;
  for (const auto& f : {name(p16, 14, "0.0.3.3"), name(p16, 14, "0.0.1.3"), name(p16, 15, "0.0.3.3"),
                        name(p16 ^ 1u, 14, "0.0.3.3"), std::string("fast_datasharing_garbage")}) {
    touch(f);
  }
  EXPECT_EQ(airs::launch::remove_data_sharing(pid, 14, dir_.string()), 2u);
  EXPECT_FALSE(exists(name(p16, 14, "0.0.3.3")));
  EXPECT_FALSE(exists(name(p16, 14, "0.0.1.3")));
  EXPECT_TRUE(exists(name(p16, 15, "0.0.3.3"))) << "another participant id";
  EXPECT_TRUE(exists(name(p16 ^ 1u, 14, "0.0.3.3"))) << "another process";
  EXPECT_TRUE(exists("fast_datasharing_garbage"));
  // Through the ledger: only once the process has gone.
  touch(name(p16, 14, "0.0.3.3"));
  airs::launch::ShmLedger ledger(dir_.string());
  EXPECT_EQ(ledger.release(::getpid(), 14), 0u) << "a live pid is left alone";
  EXPECT_EQ(ledger.release(pid, 14), 1u);
}

TEST(LaunchShmPorts, FastDdsDefaultPortMapping) {
  // Domain 0, participant 0: the well-known 7410 (discovery) and 7411 (data).
  EXPECT_EQ(airs::launch::default_port_names(0, 0), (std::vector<std::string>{"fastrtps_port7410", "fastrtps_port7411"}));
  EXPECT_EQ(airs::launch::default_port_names(134, 12), (std::vector<std::string>{"fastrtps_port40934", "fastrtps_port40935"}));
}

TEST(ParticipantIds, EachOnceThenNone) {
  airs::launch::ParticipantIds ids(3);
  EXPECT_EQ(ids.next(), 1);
  EXPECT_EQ(ids.next(), 2);
  EXPECT_EQ(ids.next(), 3);
  EXPECT_FALSE(ids.next().has_value());
  EXPECT_FALSE(ids.next().has_value());
}

}  // namespace
