// OUT/external/NAME.json: what an external service is given (docs/protocol.md#the-setup-file):
// the run's identity and timing and, for plant i / follower i, robot i as armada resolved it
// (initial values drawn), in plain numbers that read back to the same doubles.
#include <filesystem>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "armada/services/orchestrator.hpp"
#include "runtime/protocol.hpp"

namespace armada::svc {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

const char* term_name(torque_term t) { return t == torque_term::paper ? "paper" : t == torque_term::local ? "local" : "none"; }

json subtask_json(const subtask_config& s) {
  switch (s.type) {
    case subtask_config::kind::none: return {{"type", "none"}};
    case subtask_config::kind::paper_eq22: return {{"type", "paper_eq22"}};
    case subtask_config::kind::linear: {
      json rows = json::array();
      for (Eigen::Index r = 0; r < s.K.rows(); ++r) rows.push_back(vec(s.K.row(r).transpose()));
      return {{"type", "linear"}, {"K", rows}, {"offset", vec(s.offset)}};
    }
    case subtask_config::kind::joint_centering: return {{"type", "joint_centering"}, {"gain", s.gain}, {"center", vec(s.center)}};
  }
  return nullptr;
}

json robot_json(const follower_setup& f) {
  json links = json::array();
  for (const link_params& l : f.arm.links) links.push_back({{"mass", l.mass}, {"length", l.length}, {"com", l.com}, {"inertia", l.inertia}});
  const controller_config& c = f.controller;
  json controller = {{"term", term_name(c.term)},
                     {"kp", c.kp},
                     {"adapt", c.adapt},
                     {"adaptation_gain", vec(c.adaptation_gain)},
                     {"ks", c.ks},
                     {"damping", c.damping},
                     {"singular_threshold", c.singular_threshold},
                     {"torque_limit", std::isfinite(c.torque_limit) ? json(c.torque_limit) : json(nullptr)},
                     {"subtask", subtask_json(c.subtask)}};
  return {{"id", f.id},
          {"links", links},
          {"friction", f.arm.friction},
          {"q0", vec(f.q0)},
          {"qd0", vec(f.qd0)},
          {"theta_hat0", vec(f.theta_hat0)},
          {std::string(row(service_kind::plant).name), {{"engine", to_string(f.plant.engine)}, {"integrator", to_string(f.plant.integrator)}, {"model", f.plant.model}}},
          {"law", to_string(f.law)},
          {"controller", controller}};
}

}  // namespace

std::vector<std::string> write_external_setups(const scenario& sc, const service_options& so, const std::vector<std::string>& names,
                                               const std::string& out_dir) {
  std::vector<std::string> files;
  const fs::path dir = fs::path(out_dir) / "external";
  fs::create_directories(dir);
  for (const std::string& name : names) {
    json crashes = json::array();  // the whole schedule: every service knows it (windows, inputs not waited for)
    for (const crash_spec& c : sc.crashes)
      crashes.push_back({{"service", c.service}, {"kill_step", c.kill_step},
                         {"restart_step", c.restart_step ? json(*c.restart_step) : json(nullptr)}});
    json doc = {{"service", name},
                {"protocol", protocol::version},
                {"run_id", so.run_id},
                {"domain", so.domain},
                {"partition", so.partition},
                {"mode", to_string(sc.mode)},
                {"dds_config", so.dds_config},
                {"representation", dds::to_string(representation_of(sc))},
                {"lease_s", so.lease},
                {"step_ns", sc.sim.step.ns()},
                {"substep_ns", sc.sim.substep.ns()},
                {"steps", sc.sim.duration / sc.sim.step},
                {"realtime_factor", sc.realtime_factor},
                {"deadline_periods", sc.deadline_periods},
                {"lockstep_timeout_s", sc.lockstep_timeout},
                {"sample_period_steps", sc.output.sample_period / sc.sim.step},
                {"gravity", {sc.sim.gravity.x(), sc.sim.gravity.y()}},
                {"followers", sc.sim.followers.size()},
                {"observer", !sc.sim.followers.empty() && sc.sim.followers.front().observer.has_value()},
                {"faults", sc.sim.faults.any()},
                {"crashes", crashes}};
    const service_id id = *parse_service_id(name);
    if (id.info().indexed) doc["robot"] = robot_json(sc.sim.followers.at(static_cast<std::size_t>(id.index - 1)));
    const fs::path file = dir / (name + ".json");
    std::ofstream f(file);
    f << doc.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write " + file.string());
    files.push_back(file.string());
  }
  return files;
}

}  // namespace armada::svc
