#include "armada/plants.hpp"
#include "armada/commands.hpp"

#include <unistd.h>

#include "parallel.hpp"

#include <chrono>
#include <filesystem>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <ostream>
#include <thread>

#include "armada/error.hpp"
#include "armada/exit_status.hpp"
#include "armada/graph.hpp"
#include "armada/out_dir.hpp"
#include "armada/recorder.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "armada/substep_check.hpp"

namespace armada {

namespace {

std::string number_text(double v) {
  std::string t;
  append_number(t, v);
  return t;
}

/// "paper, controller paper, adaptive", "pd, kp 20, ...", "plugin task-pid (FILE), ..."
/// (`law`: the follower's, as the simulator built it).
std::string law_text(const follower_setup& f, const controller_law& law) {
  std::string t = to_string(f.law);
  if (f.law == law_kind::pd)
    return t + ", kp " + number_text(f.pd.kp) + ", kd " + number_text(f.pd.kd) + ", joint damping " + number_text(f.pd.joint_damping) +
           (f.pd.gravity_compensation ? ", gravity compensated" : ", no gravity compensation");
  if (f.law == law_kind::plugin) {
    t.append(" ").append(law.name()).append(" (").append(f.plugin.library).append(")");
    std::string names;
    for (const auto& n : law.parameter_names()) names.append(names.empty() ? "" : " ").append(n);
    return t + (names.empty() ? ", no parameters" : ", parameters " + names);
  }
  t += std::string(", controller ") + to_string(f.controller.term) + (f.controller.adapt ? ", adaptive" : ", adaptation off");
  if (f.law == law_kind::composite)
    t += ", prediction gain " + number_text(f.composite.gain) + ", filter " + number_text(f.composite.filter) + " rad/s";
  return t;
}

void print_matrix(std::ostream& out, const Eigen::MatrixXd& m, const char* indent) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out << indent << '[';
    // + 0.0 turns -0 (an off-diagonal -a_ij with a_ij = 0) into 0.
    for (Eigen::Index j = 0; j < m.cols(); ++j) out << (j ? ", " : "") << std::setw(6) << m(i, j) + 0.0;
    out << "]\n";
  }
}

/// Forwards every step to the recorder and, with the leader observer, keeps per follower
/// the largest |x_d_hat - x_d| and its RMS over the last 10 s.
class estimate_tee final : public step_observer {
public:
  estimate_tee(step_observer& inner, sim_time end) : inner_(inner), tail_from_(end.seconds() - 10.0) {}
  void on_step(std::int64_t k, sim_time t, const leader_sample& L, std::span<const follower_view> f) override {
    inner_.on_step(k, t, L, f);
    if (f.empty() || !f.front().estimate) return;
    max_.resize(f.size());
    sq_.resize(f.size());
    n_.resize(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double e = (f[i].estimate->x - L.x).norm();
      max_[i] = std::max(max_[i], e);
      if (t.seconds() > tail_from_) {
        sq_[i] += e * e;
        ++n_[i];
      }
    }
  }
  bool any() const { return !max_.empty(); }
  double max(std::size_t i) const { return max_[i]; }
  double rms_tail(std::size_t i) const { return n_[i] ? std::sqrt(sq_[i] / static_cast<double>(n_[i])) : 0.0; }

private:
  step_observer& inner_;
  double tail_from_;
  std::vector<double> max_, sq_;
  std::vector<std::int64_t> n_;
};

/// validate's answer to "does the leader reach every follower?", from what was computed.
void print_spanning_tree(std::ostream& out, const std::vector<int>& unreachable, const std::string& graph) {
  out << "spanning tree rooted at the leader: ";
  if (unreachable.empty()) out << "yes (every follower is reachable)\n";
  else
    out << "no (" << graph << ": follower" << (unreachable.size() > 1 ? "s " : " ") << format_ids(unreachable)
        << " cannot be reached)\n";
}

scenario load_for_validate(const std::string& path, std::ostream& out, const std::vector<std::string>& overrides) {
  try {
    return load_scenario(path, std::nullopt, plant_engines(), overrides);
  } catch (const scenario_error& e) {
    // The loader refuses a graph without a spanning tree: say "no" before the error (exit 2).
    if (e.no_spanning_tree) print_spanning_tree(out, e.no_spanning_tree->followers, e.no_spanning_tree->graph);
    throw;
  }
}

}  // namespace

namespace {
/// The sub-step check's lines: per follower the largest deviation from the run at h / 4.
void print_substep_check(std::ostream& out, const substep_check& c) {
  out << "sub-step check: time.substep " << c.substep.seconds() * 1e3 << " ms against " << c.reference.seconds() * 1e3 << " ms over "
      << c.horizon.seconds() << " s (the integration error accepted: about this much)\n";
  for (const substep_deviation& d : c.followers) {
    out << "  follower " << d.id << ": max |dx| " << std::setprecision(3) << d.max_dx << " m, max |dq| " << d.max_dq << " rad";
    if (d.diverged) out << " (compared up to t = " << d.diverged->seconds() << " s, where a run diverged)";
    out << "\n";
  }
}
}  // namespace

int validate_command(const std::string& path, std::ostream& out, const std::vector<std::string>& overrides, double check_horizon) {
  const scenario sc = load_for_validate(path, out, overrides);
  // What simulate constructs, built and dropped: whatever it would refuse, validate
  // refuses with the same message.
  const simulator check(sc.sim);
  const network_graph g(sc.sim.adjacency, sc.sim.leader_weights);
  out << "scenario " << sc.name << " (" << path << ")\n";
  for (const std::string& s : sc.overrides) out << "  --set " << s << "\n";
  out << "  time: step " << sc.sim.step.seconds() << " s, RK4 sub-step " << sc.sim.substep.seconds() << " s";
  if (const auto& a = sc.substep_auto)
    out << " (auto: the largest within time.tolerance " << a->tolerance << " m, estimated deviation " << std::setprecision(3) << a->estimate
        << std::setprecision(6) << " m over a " << a->horizon.seconds() << " s trial)";
  out << ", duration " << sc.sim.duration.seconds() << " s, mode " << to_string(sc.mode) << "\n";
  out << "  followers: " << g.size() << "\n";
  for (std::size_t i = 0; i < sc.sim.followers.size(); ++i) {
    const follower_setup& f = sc.sim.followers[i];
    out << "    " << f.id << ": " << f.arm.links.size() << " links, law " << law_text(f, *check.followers()[i].law) << ", plant "
        << to_string(f.plant.engine)
        << (f.plant.engine == plant_engine_kind::mujoco ? (f.plant.model.empty() ? " (generated model, " : " (" + f.plant.model + ", ") +
                                                              to_string(f.plant.integrator) + ")"
                                                        : std::string())
        << "\n";
  }
  if (!sc.crashes.empty()) {
    out << "crashes (lockstep: at exact steps; realtime: at their ticks)\n";
    for (const crash_spec& c : sc.crashes) {
      out << "  " << c.service << ": dies after step " << c.kill_step - 1 << ", down from step " << c.kill_step << " (t = " << c.at.seconds()
          << " s)";
      if (c.restart_step && !parse_service_id(c.service)->info().stepped)  // (the topology has no steps: nothing waits for it)
        out << ", restarted at once: its lists are published again as soon as it is up\n";
      else if (c.restart_step)
        out << ", rejoins at step " << *c.restart_step << " (t = " << sim_time::at_step(*c.restart_step, sc.sim.step).seconds() << " s)\n";
      else out << ", for good\n";
    }
  }
  out << "graph (receiver <- sender: weight)\n";
  for (int i = 0; i < g.size(); ++i) {
    if (g.leader_weights()[i] > 0) out << "  " << i + 1 << " <- leader: " << g.leader_weights()[i] << "\n";
    for (const auto& nb : g.neighbours(i)) out << "  " << i + 1 << " <- " << nb.index + 1 << ": " << nb.weight << "\n";
  }
  out << "H = L + B\n";
  print_matrix(out, g.H(), "  ");
  out << "P (" << (sc.P_given ? "given" : "computed: diag(eta_i / xi_i), xi = H^-1 1, eta = H^-T 1") << ")\n";
  print_matrix(out, sc.P, "  ");
  const Eigen::VectorXd ev = g.lyapunov_eigenvalues(sc.P);
  out << "eigenvalues of P H + H^T P:";
  for (Eigen::Index k = 0; k < ev.size(); ++k) out << ' ' << std::setprecision(6) << ev[k];
  out << (ev.minCoeff() > 0 ? "  (positive definite)\n" : "  (NOT positive definite)\n");
  const std::vector<int> unreachable = network_graph::unreachable(g.adjacency(), g.leader_weights());
  print_spanning_tree(out, unreachable, "graph");
  if (!sc.sim.followers.empty() && sc.sim.followers.front().observer) {
    Eigen::VectorXd mu(static_cast<Eigen::Index>(sc.sim.followers.size()));
    for (std::size_t i = 0; i < sc.sim.followers.size(); ++i) mu[static_cast<Eigen::Index>(i)] = sc.sim.followers[i].observer->mu;
    out << "leader observer: gains";
    for (Eigen::Index i = 0; i < mu.size(); ++i) out << ' ' << mu[i];
    out << ", exosystem of " << make_leader(sc.sim.leader)->exosystem()->dim() << " states; spectral radius of I - step diag(gain) H: "
        << std::setprecision(4) << observer_spectral_radius(g.H(), mu, sc.sim.step.seconds()) << " (< 1: estimates converge)\n";
    out << "  the leader's state reaches followers";
    for (int i = 0; i < g.size(); ++i)
      if (g.leader_weights()[i] > 0) out << ' ' << i + 1;
    out << " only\n";
  }
  if (check_horizon > 0) print_substep_check(out, check_substep(sc.sim, sim_duration::from_seconds(check_horizon)));
  return ev.minCoeff() > 0 && unreachable.empty() ? code(exit_status::ok) : code(exit_status::failed);
}

int simulate_command(const simulate_options& o, std::ostream& out) {
  scenario sc = load_scenario(o.scenario_path, o.seed, plant_engines(), o.overrides);
  if (o.duration != 0.0) override_duration(sc, o.duration);  // 0: not given (the CLI refuses nan and <= 0)
  const int threads = o.threads > 0 ? o.threads : default_step_threads(sc.sim.followers.size(), sc.sim.step / sc.sim.substep, std::thread::hardware_concurrency());
  simulator sim(sc.sim, threads);  // refuses what validate refuses, before any output exists
  prepare_out_dir(o.out_dir, o.force, [](const std::string& name) { return name == "summary.json" || name == "trajectory.csv"; });
  const auto dir = std::filesystem::path(o.out_dir);
  run_recorder rec(sc, (dir / "trajectory.csv").string());
  estimate_tee tee(rec, sim_time::at_step(sim.steps(), sc.sim.step));
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(&tee);
  rec.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run_info info;
  info.steps = sim.steps();
  info.wall_seconds = wall;
  info.links = sim.link_statistics();
  info.laws = rec.laws();
  info.threads = threads;
  if (o.check_substep) info.integration_check = check_substep(sc.sim);
  write_summary((dir / "summary.json").string(), sc, rec.statistics(), info);
  out << "simulated " << sc.sim.duration.seconds() << " s in " << std::setprecision(3) << wall << " s wall ("
      << sc.sim.duration.seconds() / wall << "x real time)\n";
  for (std::size_t i = 0; i < rec.statistics().size(); ++i) {
    const auto& s = rec.statistics()[i];
    out << "  follower " << sc.sim.followers[i].id << ": " << std::setprecision(4);
    if (!s.diverged()) {
      out << "final |e| " << s.last_e_norm() << " m, RMS |e| last 10 s " << s.rms_tail() << " m";
      if (auto tb = s.t_below(2)) out << ", |e| < 1e-3 from t = " << *tb << " s";
    } else {
      out << "DIVERGED at t = " << s.diverged()->seconds() << " s";
      if (s.measured_steps() > 0) out << " (|e| " << s.last_e_norm() << " m at the last finite step)";
      else out << " (at its first step: nothing measured)";
    }
    out << "\n";
    if (tee.any())
      out << "    leader estimate: max |x_d_hat - x_d| " << std::setprecision(4) << tee.max(i) << " m, RMS last 10 s " << tee.rms_tail(i)
          << " m\n";
  }
  // Divergence is a result (the paper's gains diverge for many seeds), but the run is not a
  // solution from then on: it is said here, in summary.json (run.diverged) and by exit 5.
  std::vector<std::string> diverged;
  for (std::size_t i = 0; i < rec.statistics().size(); ++i)
    if (const auto d = rec.statistics()[i].diverged()) {
      std::ostringstream os;
      os << sc.sim.followers[i].id << " at t = " << d->seconds() << " s";
      diverged.push_back(os.str());
    }
  if (!diverged.empty()) {
    out << "DIVERGED: follower";
    for (std::size_t k = 0; k < diverged.size(); ++k) out << (k ? ", follower " : " ") << diverged[k];
    out << "\n  (a non-finite torque or state: from then on its rows in trajectory.csv are not a solution; summary.json lists\n"
           "  it in run.diverged and gives null for what was not measured)\n";
  }
  if (info.integration_check) print_substep_check(out, *info.integration_check);
  out << "wrote " << (dir / "summary.json").string() << " and " << (dir / "trajectory.csv").string() << "\n";
  return code(diverged.empty() ? exit_status::ok : exit_status::diverged);
}

}  // namespace armada
