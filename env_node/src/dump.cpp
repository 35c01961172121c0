#include "airs/env/dump.hpp"

#include <cmath>

#include "airs/env/geometry.hpp"

namespace airs::env {

using json = nlohmann::ordered_json;

namespace {

json vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) a.push_back(v[i]);
    else a.push_back(nullptr);  // JSON has no infinity: an unmeetable latency
  }
  return a;
}

json vec(const std::vector<double>& v) { return json(v); }

json pos(const Vec3& p) { return json::array({p.x(), p.y(), p.z()}); }

}  // namespace

json complex_matrix_json(const MatrixXc& m) {
  json re = json::array(), im = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json rr = json::array(), ii = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      rr.push_back(m(r, c).real());
      ii.push_back(m(r, c).imag());
    }
    re.push_back(std::move(rr));
    im.push_back(std::move(ii));
  }
  return json{{"re", std::move(re)}, {"im", std::move(im)}};
}

json dump_interval(const Scenario& sc, const State& st, const ShortAction& action, const Outcome& out) {
  const ScenarioConfig& c = sc.config();
  json states = json::array();
  for (const DirsState& s : c.dirs_states) states.push_back(json::array({s.phase_rad, s.amplitude}));
  json j;
  j["schema"] = kStepDumpSchema;
  j["seed"] = c.seed;
  j["clock"] = {{"episode", st.clock.episode},
                {"long_index", st.clock.long_index},
                {"short_index", st.clock.short_index},
                {"step_index", st.clock.step_index(c.short_per_long, c.long_per_episode)}};
  const char* jammer = c.jammer == JammerKind::kDirs ? "dirs" : c.jammer == JammerKind::kActive ? "active" : "none";
  j["config"] = {{"K", c.num_ues},
                 {"M", c.ap_antennas},
                 {"N_A", c.airs_elements},
                 {"N_D", c.dirs_elements},
                 {"wavelength_m", c.wavelength_m},
                 {"spacing_m", c.spacing_m},
                 {"bandwidth_hz", c.bandwidth_hz},
                 {"noise_w", c.noise_w},
                 {"tx_power_w", vec(c.tx_power_w)},
                 {"f_local_hz", vec(c.f_local_hz)},
                 {"f_server_hz", c.f_server_hz},
                 {"cycles_per_bit", c.cycles_per_bit},
                 {"kappa", c.kappa},
                 {"t_max_s", c.t_max_s},
                 {"r_min_bps", c.r_min_bps},
                 {"lambda1", c.lambda1},
                 {"lambda2", c.lambda2},
                 {"rician_k", {{"DS", c.rician_k_ds}, {"UA", c.rician_k_ua}, {"AS", c.rician_k_as}}},
                 {"dirs_states", states},
                 {"extra_loss_db", {{"US", c.extra_loss_us_db}, {"UD", c.extra_loss_ud_db}, {"DS", c.extra_loss_ds_db},
                                    {"UA", c.extra_loss_ua_db}, {"AS", c.extra_loss_as_db}}},
                 {"jammer", jammer}};
  json ues = json::array();
  for (const Vec3& u : sc.ue_positions()) ues.push_back(pos(u));
  j["positions"] = {{"ap", pos(c.ap_position)}, {"dirs", pos(c.dirs_position)}, {"airs", pos(st.airs.position)}, {"ues", ues}};
  j["path_loss_db"] = {{"US", vec(sc.path_loss_us_db())},
                       {"UD", vec(sc.path_loss_ud_db())},
                       {"UA", vec(st.airs.path_loss_ua_db)},
                       {"DS", sc.path_loss_ds_db()},
                       {"AS", st.airs.path_loss_as_db}};
  j["los"] = {{"H_DS", complex_matrix_json(sc.los_ds())},
              {"H_UA", complex_matrix_json(st.airs.los_ua)},
              {"H_AS", complex_matrix_json(st.airs.los_as)}};
  j["channels"] = {{"H_US", complex_matrix_json(st.ch.h_us)},
                   {"H_UD", complex_matrix_json(st.ch.h_ud)},
                   {"H_DS", complex_matrix_json(st.ch.h_ds)},
                   {"H_UA", complex_matrix_json(st.ch.h_ua)},
                   {"H_AS", complex_matrix_json(st.ch.h_as)}};
  if (c.jammer == JammerKind::kActive) {
    j["channels"]["h_J"] = complex_matrix_json(st.ch.h_aj);
    j["config"]["aj_power_w"] = c.aj_power_w;
    j["positions"]["aj"] = pos(c.aj_position);
  }
  j["theta_A"] = vec(action.airs_phase);
  Eigen::VectorXd dirs_phase(st.dirs_state.size()), dirs_amp(st.dirs_state.size());
  for (Eigen::Index i = 0; i < st.dirs_state.size(); ++i) {
    const DirsState& s = c.dirs_states[static_cast<std::size_t>(st.dirs_state[i])];
    dirs_phase[i] = s.phase_rad;
    dirs_amp[i] = s.amplitude;
  }
  j["dirs_phase"] = vec(dirs_phase);
  j["dirs_amplitude"] = vec(dirs_amp);
  j["workload_bits"] = vec(st.workload_bits);
  j["offload_ratio"] = vec(action.offload_ratio);
  j["W"] = complex_matrix_json(out.w);
  j["results"] = {{"sinr", vec(out.sinr)},
                  {"rate_bps", vec(out.rate_bps)},
                  {"t_local_s", vec(out.t_local_s)},
                  {"t_offload_s", vec(out.t_offload_s)},
                  {"latency_s", vec(out.latency_s)},
                  {"energy_local_j", vec(out.energy_local_j)},
                  {"energy_offload_j", vec(out.energy_offload_j)},
                  {"energy_j", vec(out.energy_j)},
                  {"penalty", vec(out.penalty)},
                  {"utility", vec(out.utility)},
                  {"r_out", vec(out.r_out)},
                  {"reward", out.reward}};
  return j;
}

}  // namespace airs::env
