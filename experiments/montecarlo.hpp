// Parallel Monte-Carlo over independent realisations, with progress.
//
// run_realisations(n, width, threads, progress, f) calls f(r, row) for every
// realisation r in [0, n), each on some worker thread, and returns the n x
// width matrix of rows. A realisation's randomness must depend on r only
// (streams keyed by r), so results do not depend on the thread count.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <Eigen/Core>

namespace airs::experiments {

// Prints "label done/total (pct) ETA" to stderr about once a second.
class Progress {
 public:
  Progress(std::string label, long total);
  ~Progress();
  void add(long n = 1) { done_.fetch_add(n, std::memory_order_relaxed); }

 private:
  void print(bool final_line);
  std::string label_;
  long total_;
  std::atomic<long> done_{0};
  std::chrono::steady_clock::time_point start_;
  bool tty_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread printer_;
};

// Calls f(i) for every i in [0, n) on `threads` threads (the caller's among
// them), each index once, taken in order as threads come free.
template <typename F>
void parallel_for(int n, int threads, F f) {
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) f(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
}

template <typename F>
Eigen::MatrixXd run_realisations(int n, int width, int threads, Progress& progress, F f) {
  Eigen::MatrixXd out(n, width);
  parallel_for(n, threads, [&](int r) {
    thread_local Eigen::VectorXd row;
    row.resize(width);
    f(r, row);
    out.row(r) = row.transpose();
    progress.add();
  });
  return out;
}

// Mean and half-width of the normal 95% confidence interval of a column.
struct Estimate {
  double mean = 0.0;
  double ci95 = 0.0;
  long n = 0;
};
Estimate estimate(const Eigen::VectorXd& x);

// Ratio of means mean(a) / mean(b) of paired samples, with a delta-method
// 95% interval.
Estimate ratio_of_means(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace airs::experiments
