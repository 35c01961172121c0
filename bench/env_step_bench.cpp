// Cost of one short interval of the simulator at the paper's size and a
// larger one, beside the cost of drawing its Gaussian numbers alone.
//
//   build/bench/env_step_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <complex>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "airs/env/config.hpp"
#include "airs/env/optimizer.hpp"
#include "airs/env/random.hpp"
#include "airs/env/scenario.hpp"

namespace {

using namespace airs::env;

ScenarioConfig sized(int k, int nd) {
  ScenarioConfig c;
  c.num_ues = k;
  c.ap_antennas = k > 12 ? 16 : 12;  // zero-forcing needs M >= K
  c.airs_elements = 128;
  c.dirs_elements = nd;
  c.seed = 42;
  return c;
}

std::size_t gaussians_per_step(const ScenarioConfig& c) {
  const std::size_t k = static_cast<std::size_t>(c.num_ues), m = static_cast<std::size_t>(c.ap_antennas),
                    na = static_cast<std::size_t>(c.airs_elements), nd = static_cast<std::size_t>(c.dirs_elements);
  return m * k + nd * k + nd * m + na * k + na * m;  // complex samples
}

// begin_interval + evaluate with fresh fading, DIRS slot and workload each step.
void BM_ShortStep(benchmark::State& state) {
  const Scenario sc(sized(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
  State st = sc.initial_state();
  ShortAction a;
  a.offload_ratio = Eigen::VectorXd::Constant(sc.num_ues(), 0.5);
  a.airs_phase = Eigen::VectorXd::LinSpaced(sc.airs_elements(), 0.0, 6.0);
  Outcome out;
  for (auto _ : state) {
    begin_interval(sc, st);
    evaluate(sc, st, a, out);
    advance(sc, st, out);
    benchmark::DoNotOptimize(out.reward);
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["gaussians"] = static_cast<double>(gaussians_per_step(sc.config()));
}

// The parts of BM_ShortStep: begin_interval alone, and evaluate on one drawn
// interval (effective channel, zero-forcing, SINR, costs).
void BM_BeginInterval(benchmark::State& state) {
  const Scenario sc(sized(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
  State st = sc.initial_state();
  for (auto _ : state) {
    begin_interval(sc, st);
    ++st.clock.short_index;  // fresh draws each time, as in a run
    benchmark::DoNotOptimize(st.jam.data());
  }
}

void BM_Evaluate(benchmark::State& state) {
  const Scenario sc(sized(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
  State st = sc.initial_state();
  begin_interval(sc, st);
  ShortAction a;
  a.offload_ratio = Eigen::VectorXd::Constant(sc.num_ues(), 0.5);
  a.airs_phase = Eigen::VectorXd::LinSpaced(sc.airs_elements(), 0.0, 6.0);
  Outcome out;
  for (auto _ : state) {
    evaluate(sc, st, a, out);
    benchmark::DoNotOptimize(out.reward);
  }
}

// The Gaussian draws of one step, with the generator the step uses.
void BM_GaussiansOnly(benchmark::State& state) {
  const ScenarioConfig c = sized(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const std::size_t n = gaussians_per_step(c);
  std::vector<std::complex<double>> buf(n);
  std::uint64_t t = 0;
  for (auto _ : state) {
    Rng rng = make_stream(c.seed, Stream::kFadingDS, t++);
    fill_complex_normal(rng, buf.data(), n);
    benchmark::DoNotOptimize(buf.data());
    benchmark::ClobberMemory();
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// The same count with the standard library's generator, for comparison.
void BM_GaussiansStdLib(benchmark::State& state) {
  const ScenarioConfig c = sized(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const std::size_t n = gaussians_per_step(c);
  std::vector<std::complex<double>> buf(n);
  std::mt19937_64 gen(42);
  std::normal_distribution<double> normal(0.0, std::sqrt(0.5));
  for (auto _ : state) {
    for (auto& z : buf) z = {normal(gen), normal(gen)};
    benchmark::DoNotOptimize(buf.data());
    benchmark::ClobberMemory();
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// The model-based short action (MM phases + optimal ratios) on a drawn interval.
void BM_ModelBasedAction(benchmark::State& state) {
  const Scenario sc(sized(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
  State st = sc.initial_state();
  begin_interval(sc, st);
  Outcome out;
  for (auto _ : state) {
    ShortAction a = model_based_action(sc, st, &out);
    benchmark::DoNotOptimize(a.offload_ratio.data());
  }
}

// The two AIRS phase optimisers on 16 drawn intervals of the calibrated
// scenario (launch/paper_calibrated.yaml, N_A = 128): time per call and the
// zero-forcing sum rate they reach (bit/s/Hz, mean over the intervals).
void BM_Phases(benchmark::State& state) {
  const auto objective = static_cast<PhaseObjective>(state.range(0));
  const Scenario sc(load_scenario_file(AIRS_LAUNCH_DIR "/paper_calibrated.yaml", kLaunchFileSections));
  std::vector<State> states;
  for (int r = 0; r < 16; ++r) {
    State st = sc.initial_state();
    st.clock.episode = r;
    begin_interval(sc, st);
    states.push_back(st);
  }
  const Eigen::VectorXd snr = sc.tx_power_w() / sc.config().noise_w;
  double rate = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    const State& st = states[i++ % states.size()];
    const Eigen::VectorXd phase = optimize_airs_phases(sc, st, objective);
    benchmark::DoNotOptimize(phase.data());
  }
  for (const State& st : states) {
    rate += zf_sum_rate(PilotCsi{st.ch.h_us, st.ch.h_ua, st.ch.h_as}, optimize_airs_phases(sc, st, objective), snr);
  }
  state.counters["bit/s/Hz"] = rate / static_cast<double>(states.size());
  state.SetLabel(phase_objective_name(objective));
}

void Sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"K", "N_D"});  // M = 12 (16 for K = 15), N_A = 128
  b->Args({3, 1024});
  b->Args({15, 2048});
}

BENCHMARK(BM_ShortStep)->Apply(Sizes);
BENCHMARK(BM_GaussiansOnly)->Apply(Sizes);
BENCHMARK(BM_BeginInterval)->Apply(Sizes);
BENCHMARK(BM_Evaluate)->Apply(Sizes);
BENCHMARK(BM_GaussiansStdLib)->Apply(Sizes);
BENCHMARK(BM_ModelBasedAction)->Apply(Sizes);
BENCHMARK(BM_Phases)
    ->Arg(static_cast<int>(PhaseObjective::kChannelPower))
    ->Arg(static_cast<int>(PhaseObjective::kZfSumRate))
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
