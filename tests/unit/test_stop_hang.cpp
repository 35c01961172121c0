// exit_if_stop_hangs (node.hpp): a node whose stop hangs after its outputs are
// complete ends with exit code 0 and a log line; one whose stop ends in time
// is not cut short. Death tests: each case runs in a child process.
#include <gtest/gtest.h>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "airs/dds/node.hpp"

namespace airs::dds {
namespace {

std::shared_ptr<spdlog::logger> stderr_logger() {
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(std::cerr);
  return std::make_shared<spdlog::logger>("node", sink);
}

TEST(StopHang, AHangingStopEndsTheProcessWithExitCodeZeroAndSaysWhy) {
  EXPECT_EXIT(
      {
        exit_if_stop_hangs(stderr_logger(), std::chrono::milliseconds(100));
        std::this_thread::sleep_for(std::chrono::seconds(20));  // a teardown that never returns
        std::exit(3);
      },
      ::testing::ExitedWithCode(0), "stop did not end 0.1 s after the outputs were complete");
}

TEST(StopHang, AStopThatEndsInTimeKeepsItsOwnExitCode) {
  EXPECT_EXIT(
      {
        exit_if_stop_hangs(stderr_logger(), std::chrono::milliseconds(2000));
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        std::fprintf(stderr, "teardown done\n");
        std::exit(3);
      },
      ::testing::ExitedWithCode(3), "teardown done");
}

}  // namespace
}  // namespace airs::dds
