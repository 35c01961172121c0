// Unit tests of the Slurm side of airs::sweep_core (slurm.hpp): the job
// array's batch script, run by bash here as a Slurm task would run it (with
// SLURM_ARRAY_* set and a stand-in launcher that records its arguments), the
// task reports, and the parsing of squeue and sbatch output. No Slurm: the
// script's Slurm-facing part is checked by tests/system/slurm.
#include <gtest/gtest.h>
#include <sys/file.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "run_state.hpp"
#include "slurm.hpp"

namespace {

namespace fs = std::filesystem;
using namespace airs::sweep;

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p);
  out << text;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t from = 0;
  while (from < text.size()) {
    const std::size_t nl = text.find('\n', from);
    out.push_back(text.substr(from, nl == std::string::npos ? std::string::npos : nl - from));
    if (nl == std::string::npos) break;
    from = nl + 1;
  }
  return out;
}

std::string short_hostname() {
  char buf[256] = {0};
  ::gethostname(buf, sizeof buf - 1);
  std::string h = buf;
  return h.substr(0, h.find('.'));
}

class SlurmScriptTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "airs_slurm_test_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    out_ = dir_ / "sweep dir";  // a space: every path in the script must be quoted
    for (int k = 0; k < 3; ++k) {
      RunSpec r;
      r.scheme = "random";
      r.seed = static_cast<std::uint64_t>(k + 1);
      r.episodes = 2 + k;
      r.rel_dir = fs::path("random") / "N_A=4" / ("seed" + std::to_string(k + 1));
      runs_.push_back(r);
    }
    // Stands in for airs_launch: its arguments one per line, then exit code $FAKE_RC.
    launcher_ = dir_ / "bin" / "fake launcher";
    write(launcher_, "#!/bin/bash\nprintf '%s\\n' \"$0\" \"$@\" > \"$FAKE_ARGS\"\necho 'launcher output'\nexit \"${FAKE_RC:-0}\"\n");
    fs::permissions(launcher_, fs::perms::owner_all);
    for (const RunSpec& r : runs_) fs::create_directories((out_ / r.rel_dir).parent_path());
    fs::create_directories(out_ / "slurm");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  SlurmArray array(int max_parallel = 2) {
    SlurmArray a;
    a.out_dir = out_;
    a.launcher = launcher_;
    a.max_parallel = max_parallel;
    a.first_domain = 40;
    a.domains = 2;
    a.lock_dir = dir_ / "locks";
    for (const RunSpec& r : runs_) a.runs.push_back(&r);
    return a;
  }

  // Runs the script as array task `task` of job 77; returns bash's exit code.
  int run_task(const std::string& script, int task, int launcher_rc) {
    write(dir_ / "job.sh", script);
    const std::string cmd = "cd '" + dir_.string() + "' && SLURM_ARRAY_JOB_ID=77 SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                            " FAKE_RC=" + std::to_string(launcher_rc) + " FAKE_ARGS='" + (dir_ / "args.txt").string() +
                            "' bash job.sh > task.out 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_, out_, launcher_;
  std::vector<RunSpec> runs_;
};

TEST(SlurmArrayRange, WithAndWithoutALimit) {
  EXPECT_EQ(array_range(8, 2), "0-7%2");
  EXPECT_EQ(array_range(1, 0), "0-0");
  EXPECT_THROW(array_range(0, 1), std::invalid_argument);
}

TEST_F(SlurmScriptTest, DirectivesNameTheArrayAndItsFiles) {
  const std::string s = slurm_script(array());
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  EXPECT_NE(s.find("\n#SBATCH --array=0-2%2\n"), std::string::npos) << s;
  EXPECT_NE(s.find("\n#SBATCH --output=" + (out_ / "slurm" / "job%A_task%a.out").string() + "\n"), std::string::npos) << s;
  EXPECT_NE(s.find("\n#SBATCH --chdir=" + out_.string() + "\n"), std::string::npos);
  EXPECT_EQ(s.find("--partition"), std::string::npos) << "no partition line without a partition";
  SlurmArray a = array(0);
  a.partition = "long";
  const std::string p = slurm_script(a);
  EXPECT_NE(p.find("\n#SBATCH --partition=long\n"), std::string::npos);
  EXPECT_NE(p.find("\n#SBATCH --array=0-2\n"), std::string::npos);
  // Every #SBATCH line comes before the first command, or sbatch ignores it.
  bool commands = false;
  for (const std::string& l : lines(p)) {
    if (l.rfind("#SBATCH", 0) == 0) {
      EXPECT_FALSE(commands) << l;
    }
    if (!l.empty() && l[0] != '#') commands = true;
  }
}

TEST_F(SlurmScriptTest, ATaskRunsItsRunsLaunchCommandAndReports) {
  const std::string script = slurm_script(array());
  EXPECT_EQ(run_task(script, 1, 0), 0) << read_text(dir_ / "task.out");
  // The launcher got exactly the local executor's command, with the task's domain.
  std::vector<std::string> want = launch_command(launcher_, out_, runs_[1], "40");
  std::vector<std::string> got = lines(read_text(dir_ / "args.txt"));
  if (!got.empty() && got.back().empty()) got.pop_back();
  EXPECT_EQ(got, want);
  EXPECT_EQ(read_text(out_ / runs_[1].rel_log()), "launcher output\n");
  const auto rep = read_task_report(task_report_path(out_, "77", 1));
  ASSERT_TRUE(rep.has_value()) << read_text(task_report_path(out_, "77", 1));
  EXPECT_EQ(rep->state, "done");
  EXPECT_EQ(rep->exit_code, 0);
  EXPECT_EQ(rep->domain, 40);
  EXPECT_EQ(rep->node, short_hostname());
  EXPECT_GT(rep->started_epoch_s, 1.6e9);
  EXPECT_GE(rep->wall_s(), 0.0);
  EXPECT_LT(rep->wall_s(), 60.0);
  EXPECT_FALSE(fs::exists(task_report_path(out_, "77", 0))) << "task 1 wrote task 0's report";
}

TEST_F(SlurmScriptTest, AFailingLauncherFailsTheTaskWithItsExitCode) {
  EXPECT_EQ(run_task(slurm_script(array()), 2, 3), 3);
  const auto rep = read_task_report(task_report_path(out_, "77", 2));
  ASSERT_TRUE(rep.has_value());
  EXPECT_EQ(rep->state, "failed");
  EXPECT_EQ(rep->exit_code, 3);
}

TEST_F(SlurmScriptTest, ATaskTakesTheFirstDomainNoOtherTaskHolds) {
  fs::create_directories(dir_ / "locks");
  const int fd = ::open((dir_ / "locks" / "40.lock").c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  EXPECT_EQ(run_task(slurm_script(array()), 0, 0), 0);
  EXPECT_EQ(read_task_report(task_report_path(out_, "77", 0))->domain, 41);
  // Both taken: the task fails before it starts a launcher, and says why.
  const int fd2 = ::open((dir_ / "locks" / "41.lock").c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_EQ(::flock(fd2, LOCK_EX | LOCK_NB), 0);
  fs::remove(dir_ / "args.txt");
  EXPECT_EQ(run_task(slurm_script(array()), 1, 0), 1);
  const auto rep = read_task_report(task_report_path(out_, "77", 1));
  ASSERT_TRUE(rep.has_value());
  EXPECT_EQ(rep->state, "failed");
  EXPECT_EQ(rep->domain, -1);
  EXPECT_NE(rep->note.find("no free DDS domain in 40..41"), std::string::npos) << rep->note;
  EXPECT_FALSE(fs::exists(dir_ / "args.txt")) << "the launcher ran without a domain";
  ::close(fd);
  ::close(fd2);
  // Released: the domain is free again.
  EXPECT_EQ(run_task(slurm_script(array()), 1, 0), 0);
  EXPECT_EQ(read_task_report(task_report_path(out_, "77", 1))->domain, 40);
}

TEST_F(SlurmScriptTest, AnIndexBeyondTheArrayFails) {
  EXPECT_EQ(run_task(slurm_script(array()), 3, 0), 2);
  EXPECT_FALSE(fs::exists(dir_ / "args.txt"));
}

TEST(SlurmTaskReport, RunningFinalAndIncomplete) {
  const fs::path dir = fs::temp_directory_path() / ("airs_slurm_report_" + std::to_string(::getpid()));
  write(dir / "r.yaml", "state: running\nnode: n01\ndomain: 21\njob: 5_2\nstarted_epoch_s: 1797495220.25\n");
  auto r = read_task_report(dir / "r.yaml");
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->final());
  EXPECT_EQ(r->node, "n01");
  EXPECT_EQ(r->domain, 21);
  write(dir / "r.yaml", "state: interrupted\nnode: n01\ndomain: 21\njob: 5_2\nstarted_epoch_s: 1797495220.25\n"
                        "ended_epoch_s: 1797495230.75\nexit_code: 130\nnote: 'the task got SIGTERM (scancel or the time limit)'\n");
  r = read_task_report(dir / "r.yaml");
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->final());
  EXPECT_EQ(r->exit_code, 130);
  EXPECT_DOUBLE_EQ(r->wall_s(), 10.5);
  EXPECT_EQ(r->note, "the task got SIGTERM (scancel or the time limit)");
  write(dir / "r.yaml", "state: done\nnode: n01\ndomain: 21\nstarted_epoch_s: 1\n");  // no exit code
  EXPECT_FALSE(read_task_report(dir / "r.yaml").has_value());
  write(dir / "r.yaml", "state: exploded\nnode: n01\nstarted_epoch_s: 1\nended_epoch_s: 2\nexit_code: 0\n");
  EXPECT_FALSE(read_task_report(dir / "r.yaml").has_value());
  write(dir / "r.yaml", "{{{ not yaml");
  EXPECT_FALSE(read_task_report(dir / "r.yaml").has_value());
  EXPECT_FALSE(read_task_report(dir / "missing.yaml").has_value());
  fs::remove_all(dir);
}

TEST(SlurmQueue, ParsesSqueueLines) {
  // squeue --noheader --array --states=all --format=%K|%T|%N|%r of Slurm 22.05.
  const auto q = parse_squeue("2|PENDING||JobArrayTaskLimit\n1|RUNNING|vm|None\n0|CANCELLED|vm|None\n"
                              "garbage\n|RUNNING|vm|None\n");
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[0].task, 2u);
  EXPECT_EQ(q[0].state, "PENDING");
  EXPECT_EQ(q[0].node, "");
  EXPECT_EQ(q[0].reason, "JobArrayTaskLimit");
  EXPECT_EQ(q[1].node, "vm");
  EXPECT_EQ(q[2].state, "CANCELLED");
  EXPECT_TRUE(slurm_state_active("PENDING"));
  EXPECT_TRUE(slurm_state_active("COMPLETING"));
  EXPECT_FALSE(slurm_state_active("COMPLETED"));
  EXPECT_FALSE(slurm_state_active("TIMEOUT"));
}

TEST(SlurmSbatch, JobIdFromParsableOutput) {
  EXPECT_EQ(parse_sbatch_job_id("123\n"), "123");
  EXPECT_EQ(parse_sbatch_job_id("123;cluster\n"), "123");
  EXPECT_EQ(parse_sbatch_job_id("sbatch: warning: something\n456\n"), "456");
  EXPECT_EQ(parse_sbatch_job_id("sbatch: error: Batch job submission failed\n"), "");
  EXPECT_EQ(parse_sbatch_job_id(""), "");
}

}  // namespace
