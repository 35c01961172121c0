#include "aggregate.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "plan.hpp"

namespace airs::sweep {

namespace fs = std::filesystem;

double t_quantile_975(int df) {
  // Two-sided 95% points of Student's t for 1..30 degrees of freedom.
  static const double kTable[30] = {12.706204736174698, 4.302652729749464, 3.182446305284263, 2.776445105197793,
                                    2.570581835636314,  2.446911851144969, 2.364624251592785, 2.306004135204166,
                                    2.262157162798205,  2.228138851986274, 2.200985160091640, 2.178812829667228,
                                    2.160368656462793,  2.144786687917804, 2.131449545559774, 2.119905299221254,
                                    2.109815577833317,  2.100922040241036, 2.093024054408307, 2.085963447265837,
                                    2.079613844727662,  2.073873067904015, 2.068657610419041, 2.063898561628021,
                                    2.059538552753294,  2.055529438642871, 2.051830516480283, 2.048407141795244,
                                    2.045229642132703,  2.042272456301238};
  if (df < 1) throw std::invalid_argument("t_quantile_975: df must be >= 1");
  if (df <= 30) return kTable[df - 1];
  // Cornish-Fisher expansion about the normal quantile (Abramowitz & Stegun 26.7.5).
  const double z = 1.959963984540054, n = df;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z, z9 = z7 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n) +
         (79 * z9 + 776 * z7 + 1482 * z5 - 1920 * z3 - 945 * z) / (92160 * n * n * n * n);
}

Estimate estimate(const std::vector<double>& x) {
  Estimate e;
  e.n = static_cast<int>(x.size());
  if (e.n == 0) return e;
  for (double v : x) e.mean += v;
  e.mean /= e.n;
  if (e.n < 2) return e;
  double ss = 0;
  for (double v : x) ss += (v - e.mean) * (v - e.mean);
  e.ci95 = t_quantile_975(e.n - 1) * std::sqrt(ss / (e.n - 1) / e.n);
  return e;
}

int FinalWindow::count(int episodes) const {
  if (episodes <= 0) return 0;
  if (last_percent > 0) {
    const int n = static_cast<int>(std::ceil(episodes * last_percent / 100.0 - 1e-9));
    return std::clamp(n, 1, episodes);
  }
  return std::clamp(last_episodes, 1, episodes);
}

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

void write_text(const fs::path& file, const std::string& text, AggregateResult& result) {
  std::ofstream out(file, std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + file.string());
  result.files.push_back(file);
}

bool is_number(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && errno == 0 && std::isfinite(v);
}

struct IndexedRun {
  std::string dir, scheme, point;
  int actors = 1;
};

}  // namespace

EpisodeTable read_episode_csv(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  EpisodeTable t;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(file.string() + ": empty (no header)");
  const std::vector<std::string> header = split_csv(line);
  if (header.empty() || header[0] != "episode") throw std::runtime_error(file.string() + ": the first column is not 'episode'");
  t.columns.assign(header.begin() + 1, header.end());
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = split_csv(line);
    if (cells.size() != header.size()) {
      throw std::runtime_error(file.string() + ":" + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                               " fields, the header has " + std::to_string(header.size()));
    }
    std::vector<double> row;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || end != cells[c].c_str() + cells[c].size()) {
        throw std::runtime_error(file.string() + ":" + std::to_string(lineno) + ": '" + cells[c] + "' is not a number");
      }
      if (c == 0) {
        t.episodes.push_back(static_cast<int>(v));
      } else {
        row.push_back(v);
      }
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

EpisodeTable read_run(const fs::path& run_dir, int actors) {
  EpisodeTable sum = read_episode_csv(run_dir / "metrics" / "episodes_actor0.csv");
  for (int a = 1; a < actors; ++a) {
    const fs::path f = run_dir / "metrics" / ("episodes_actor" + std::to_string(a) + ".csv");
    const EpisodeTable t = read_episode_csv(f);
    if (t.columns != sum.columns) throw std::runtime_error(f.string() + ": other columns than actor 0's");
    const std::size_t n = std::min(sum.rows.size(), t.rows.size());
    sum.rows.resize(n);
    sum.episodes.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t c = 0; c < sum.columns.size(); ++c) sum.rows[i][c] += t.rows[i][c];
    }
  }
  if (actors > 1) {
    for (auto& row : sum.rows) {
      for (double& v : row) v /= actors;
    }
  }
  return sum;
}

AggregateResult aggregate(const fs::path& sweep_dir, const fs::path& out, const AggregateOptions& options) {
  AggregateResult result;
  const fs::path plan_file = sweep_dir / "plan.yaml";
  YAML::Node plan;
  try {
    plan = YAML::LoadFile(plan_file.string());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(plan_file.string() + ": " + e.what() + " (aggregate a directory written by airs_sweep run)");
  }
  std::vector<IndexedRun> runs;
  try {
    const YAML::Node sweep = plan["sweep"];
    if (sweep.IsDefined() && sweep.IsMap()) {
      result.param = sweep["name"].as<std::string>();
      for (const auto& v : sweep["values"]) {
        result.points.push_back(result.param + "=" + value_label(v));
        const bool plain = v.IsScalar() && v.Scalar().find_first_of(",\"\n") == std::string::npos;
        result.values.push_back(plain ? v.Scalar() : value_label(v));
      }
    } else {
      result.points = {""};
      result.values = {"all"};
    }
    for (const auto& s : plan["schemes"]) result.schemes.push_back(s["name"].as<std::string>());
    for (const auto& r : plan["runs"]) {
      IndexedRun x;
      x.dir = r["dir"].as<std::string>();
      x.scheme = r["scheme"].as<std::string>();
      x.point = r["point"].as<std::string>();
      x.actors = r["actors"].IsDefined() ? r["actors"].as<int>() : 1;
      runs.push_back(x);
    }
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(plan_file.string() + ": not a plan written by airs_sweep (" + e.what() + ")");
  }
  result.numeric_values = !result.param.empty() && std::all_of(result.values.begin(), result.values.end(), is_number);

  // Per (scheme, point): the tables of its finished runs.
  std::map<std::pair<std::string, std::string>, std::vector<EpisodeTable>> groups;
  for (const IndexedRun& r : runs) {
    const fs::path dir = sweep_dir / r.dir;
    int exit_code = -1;
    try {
      const YAML::Node rep = YAML::LoadFile((dir / "run.yaml").string());
      exit_code = rep["exit_code"].as<int>();
    } catch (const YAML::Exception&) {
    }
    if (exit_code != 0) {
      result.runs_missing.push_back(r.dir);
      continue;
    }
    EpisodeTable t = read_run(dir, r.actors);
    if (result.metrics.empty()) {
      result.metrics = t.columns;
    } else if (t.columns != result.metrics) {
      throw std::runtime_error((dir / "metrics").string() + ": other columns than the first run's");
    }
    groups[{r.scheme, r.point}].push_back(std::move(t));
    ++result.runs_used;
  }
  if (result.runs_used == 0) throw std::runtime_error(sweep_dir.string() + ": no finished run to aggregate");

  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw std::runtime_error("cannot create " + out.string() + ": " + ec.message());

  std::string schemes_txt;
  for (const auto& s : result.schemes) schemes_txt += s + "\n";
  write_text(out / "schemes.txt", schemes_txt, result);

  const std::string param_col = result.param.empty() ? "point" : result.param;
  std::ostringstream summary;
  summary << "scheme," << param_col << ",metric,n,mean,ci95,final_episodes\n";
  // final[metric][point][scheme]
  std::vector<std::vector<std::vector<Estimate>>> finals(
      result.metrics.size(), std::vector<std::vector<Estimate>>(result.points.size(), std::vector<Estimate>(result.schemes.size())));
  for (std::size_t p = 0; p < result.points.size(); ++p) {
    const std::string& point = result.points[p];
    // Curves: every episode any run of this point has.
    int max_episode = -1;
    for (const auto& s : result.schemes) {
      for (const EpisodeTable& t : groups[{s, point}]) {
        for (int e : t.episodes) max_episode = std::max(max_episode, e);
      }
    }
    for (std::size_t m = 0; m < result.metrics.size(); ++m) {
      std::ostringstream csv;
      csv << "episode";
      for (const auto& s : result.schemes) csv << "," << s << "_mean," << s << "_ci95," << s << "_n";
      csv << "\n";
      for (int e = 0; e <= max_episode; ++e) {
        csv << e;
        for (const auto& s : result.schemes) {
          std::vector<double> xs;
          for (const EpisodeTable& t : groups[{s, point}]) {
            const auto it = std::find(t.episodes.begin(), t.episodes.end(), e);
            if (it != t.episodes.end()) xs.push_back(t.rows[static_cast<std::size_t>(it - t.episodes.begin())][m]);
          }
          const Estimate est = estimate(xs);
          if (est.n == 0) {
            csv << ",,,0";
          } else {
            csv << "," << fmt(est.mean) << "," << fmt(est.ci95) << "," << est.n;
          }
        }
        csv << "\n";
      }
      const std::string name = "curves_" + value_label(YAML::Node(result.metrics[m])) + (point.empty() ? "" : "_" + point) + ".csv";
      write_text(out / name, csv.str(), result);

      // Final values: per run the mean of its last episodes, then over seeds.
      for (std::size_t si = 0; si < result.schemes.size(); ++si) {
        std::vector<double> per_run;
        int window = 0;
        for (const EpisodeTable& t : groups[{result.schemes[si], point}]) {
          const int n = options.window.count(static_cast<int>(t.rows.size()));
          if (n == 0) continue;
          double sum = 0;
          for (std::size_t i = t.rows.size() - static_cast<std::size_t>(n); i < t.rows.size(); ++i) sum += t.rows[i][m];
          per_run.push_back(sum / n);
          window = std::max(window, n);
        }
        const Estimate est = estimate(per_run);
        finals[m][p][si] = est;
        result.final_episodes = std::max(result.final_episodes, window);
        summary << result.schemes[si] << "," << result.values[p] << "," << result.metrics[m] << "," << est.n << ",";
        if (est.n == 0) {
          summary << ",,0\n";
        } else {
          summary << fmt(est.mean) << "," << fmt(est.ci95) << "," << window << "\n";
        }
      }
    }
  }
  for (std::size_t m = 0; m < result.metrics.size(); ++m) {
    std::ostringstream csv;
    csv << param_col;
    for (const auto& s : result.schemes) csv << "," << s << "_mean," << s << "_ci95," << s << "_n";
    csv << "\n";
    for (std::size_t p = 0; p < result.points.size(); ++p) {
      csv << result.values[p];
      for (std::size_t si = 0; si < result.schemes.size(); ++si) {
        const Estimate& est = finals[m][p][si];
        if (est.n == 0) {
          csv << ",,,0";
        } else {
          csv << "," << fmt(est.mean) << "," << fmt(est.ci95) << "," << est.n;
        }
      }
      csv << "\n";
    }
    write_text(out / ("final_" + value_label(YAML::Node(result.metrics[m])) + ".csv"), csv.str(), result);
  }
  write_text(out / "summary.csv", summary.str(), result);
  return result;
}

}  // namespace airs::sweep
