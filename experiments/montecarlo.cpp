#include "montecarlo.hpp"

namespace airs::experiments {

Progress::Progress(std::string label, long total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), tty_(isatty(2) != 0) {
  printer_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mu_);
    const auto period = std::chrono::milliseconds(tty_ ? 500 : 5000);
    while (!cv_.wait_for(lock, period, [this] { return stop_; })) print(false);
  });
}

Progress::~Progress() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  printer_.join();
  print(true);
}

void Progress::print(bool final_line) {
  const long done = done_.load(std::memory_order_relaxed);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double frac = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  char eta[32] = "-";
  if (done > 0 && !final_line) std::snprintf(eta, sizeof eta, "%.0f s", elapsed / frac - elapsed);
  std::fprintf(stderr, "%s[%s] %ld/%ld realisations (%.0f%%) elapsed %.1f s%s%s%s", tty_ ? "\r" : "", label_.c_str(),
               done, total_, 100.0 * frac, elapsed, final_line ? "" : " ETA ", final_line ? "" : eta,
               (tty_ && !final_line) ? "   " : "\n");
  std::fflush(stderr);
}

Estimate estimate(const Eigen::VectorXd& x) {
  Estimate e;
  e.n = x.size();
  if (e.n == 0) return e;
  e.mean = x.mean();
  if (e.n > 1) {
    const double var = (x.array() - e.mean).square().sum() / static_cast<double>(e.n - 1);
    e.ci95 = 1.96 * std::sqrt(var / static_cast<double>(e.n));
  }
  return e;
}

Estimate ratio_of_means(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Estimate e;
  e.n = a.size();
  const double ma = a.mean(), mb = b.mean();
  e.mean = ma / mb;
  if (e.n > 1) {
    const double nn = static_cast<double>(e.n - 1);
    const double va = (a.array() - ma).square().sum() / nn;
    const double vb = (b.array() - mb).square().sum() / nn;
    const double cab = ((a.array() - ma) * (b.array() - mb)).sum() / nn;
    const double var = (va / (mb * mb) + ma * ma * vb / (mb * mb * mb * mb) - 2.0 * ma * cab / (mb * mb * mb)) /
                       static_cast<double>(e.n);
    e.ci95 = 1.96 * std::sqrt(std::max(var, 0.0));
  }
  return e;
}

}  // namespace airs::experiments
