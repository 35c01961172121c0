// airs_oracle: exhaustive search over the AIRS grid with the model-based
// optimiser, for the Oracle scheme and its genie reference line.
//
//   airs_oracle --config launch/local.yaml --seeds 1,2 --realisations 200 --out results/oracle.yaml
//
// Writes the best position and its utility (YAML) and every position's mean
// and interval (CSV next to it, or --csv).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"
#include "oracle.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{"airs_oracle: best AIRS grid position under the model-based optimiser (Oracle scheme)"};
  std::string config = "launch/local.yaml";
  std::string out = "results/oracle.yaml";
  std::string csv;
  std::vector<std::uint64_t> seeds;
  int realisations = 200;
  int threads = 2;
  std::string phases = "zf_sum_rate";
  app.add_option("--config", config, "Launch or scenario YAML (its scenario: or scenario_from:)")->check(CLI::ExistingFile);
  app.add_option("--seeds", seeds, "Scenario seeds to pool (UE placement); default: the file's scenario.seed")->delimiter(',');
  app.add_option("--realisations", realisations, "Realisations per seed and position")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--threads", threads, "Worker threads")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--phases", phases, "AIRS phase optimiser: zf_sum_rate (zero-forcing sum rate) or channel_power (total channel power, MM)")
      ->check(CLI::IsMember({"zf_sum_rate", "channel_power"}))
      ->capture_default_str();
  int screen_keep = 0;
  app.add_option("--screen-keep", screen_keep,
                 "Two stages: every position with channel_power phases, then this many best (and the worst) with --phases; "
                 "0: every position with --phases")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--out", out, "Output YAML")->capture_default_str();
  app.add_option("--csv", csv, "Per-position CSV (default: the YAML's name with _positions.csv)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    const airs::env::ScenarioConfig base = airs::env::load_scenario_file(config, airs::env::kLaunchFileSections);
    if (seeds.empty()) seeds.push_back(base.seed);
    std::vector<airs::env::Scenario> scenarios;
    for (std::uint64_t s : seeds) {
      airs::env::ScenarioConfig c = base;
      c.seed = s;
      scenarios.emplace_back(c);
    }
    const airs::env::PhaseObjective objective = airs::env::parse_phase_objective(phases, "--phases");
    const airs::experiments::OracleResult res =
        screen_keep > 0 ? airs::experiments::oracle_search_screened(scenarios, realisations, screen_keep, threads, objective)
                        : airs::experiments::oracle_search(scenarios, realisations, {}, threads, objective);
    const fs::path yaml(out);
    if (yaml.has_parent_path()) fs::create_directories(yaml.parent_path());
    if (csv.empty()) csv = (yaml.parent_path() / (yaml.stem().string() + "_positions.csv")).string();
    airs::experiments::write_oracle_yaml(res, config, out);
    airs::experiments::write_oracle_csv(res, csv);
    const auto& b = res.positions[static_cast<std::size_t>(res.best)];
    std::printf("airs_oracle: best of %zu positions (%g, %g, %g) m, genie utility %.6g +- %.3g bit/J; spread %.4f%% -> %s\n",
                res.positions.size(), b.position.x(), b.position.y(), b.position.z(), b.mean, b.ci95,
                100.0 * res.spread, out.c_str());
  } catch (const airs::env::ConfigError& e) {
    std::fprintf(stderr, "airs_oracle: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "airs_oracle: %s\n", e.what());
    return 1;
  }
  return 0;
}
