#include "armada/services/catalog.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <stdexcept>

namespace armada::svc {

namespace {

/// Whether robot j's followers in any topology version include i (a_ij > 0).
bool listens(const simulation_config& sim, int i, int j) {
  bool l = sim.adjacency(i - 1, j - 1) > 0;
  for (const graph_change& c : sim.graph_changes) l = l || c.adjacency(i - 1, j - 1) > 0;
  return l;
}

/// Whether follower i reads the leader: always, or with the observer only where b_i > 0
/// in some topology version (the others estimate it from their neighbours).
bool reads_leader(const simulation_config& sim, int i) {
  if (sim.followers.empty() || !sim.followers.front().observer) return true;
  bool b = sim.leader_weights(i - 1) > 0;
  for (const graph_change& c : sim.graph_changes) b = b || c.leader_weights(i - 1) > 0;
  return b;
}

const char* kind_name(topic_kind k) {
  switch (k) {
    case topic_kind::state: return "state";
    case topic_kind::durable: return "durable";
    case topic_kind::report: return "report";
    case topic_kind::log: return "log";
  }
  return "?";
}

}  // namespace

int catalog::written_ahead(const std::string& topic) { return topic.rfind("LeaderEstimate_", 0) == 0 ? 1 : 0; }

int catalog::lag(const std::string& topic, const std::string& reader) {
  const auto r = parse_service_id(reader);
  return topic.rfind("TorqueCommand_", 0) == 0 && r && r->kind == service_kind::plant ? 1 : 0;
}

void catalog::add_topic(std::string name, std::string type, topic_kind kind, bool stepped, std::vector<std::string> writers,
                        std::vector<std::string> readers) {
  topics_.push_back({std::move(name), std::move(type), std::move(writers), std::move(readers), kind, stepped});
}

catalog::catalog(const scenario& sc) {
  const simulation_config& sim = sc.sim;
  features f;
  f.followers = static_cast<int>(sim.followers.size());
  f.observer = f.followers > 0 && sim.followers.front().observer.has_value();
  f.faults = sim.faults.any();
  f.realtime = sc.mode == time_mode::realtime;
  f.listens = [&sim](int i, int j) { return listens(sim, i, j); };
  f.reads_leader = [&sim](int i) { return reads_leader(sim, i); };
  f.torque_faults = [&sim](int i) { return sim.faults.covers(link_kind::torque, i, i); };
  build(f);
}

catalog catalog::superset(int followers) {
  features f;
  f.followers = followers;
  f.observer = f.faults = f.realtime = true;
  f.listens = [](int i, int j) { return i != j; };
  f.reads_leader = [](int) { return true; };
  f.torque_faults = [](int) { return true; };
  catalog c;
  c.build(f);
  return c;
}

void catalog::build(const features& f) {
  const int N = f.followers;
  const bool observer = f.observer, faults = f.faults, realtime = f.realtime;
  auto plant = [](int i) { return service_name(service_kind::plant, i); };
  auto follower = [](int i) { return service_name(service_kind::follower, i); };
  const std::string leader = service_name(service_kind::leader), logger = service_name(service_kind::logger),
                    topology = service_name(service_kind::topology), orchestrator(orchestrator_name);
  const std::vector<std::string> all = service_names(N);
  std::vector<std::string> paced = {leader};
  for (int i = 1; i <= N; ++i) {
    paced.push_back(plant(i));
    paced.push_back(follower(i));
  }
  auto with_logger = [&logger](std::vector<std::string> v) {
    v.insert(v.begin(), logger);
    return v;
  };

  std::vector<std::string> leader_readers;
  for (int i = 1; i <= N; ++i)
    if (f.reads_leader(i)) leader_readers.push_back(follower(i));
  add_topic("LeaderState", "armada::LeaderState", topic_kind::state, true, {leader}, with_logger(leader_readers));
  std::vector<std::string> followers;
  for (int i = 1; i <= N; ++i) followers.push_back(follower(i));
  add_topic("NeighbourList", "armada::NeighbourList", topic_kind::durable, false, {topology}, with_logger(followers));
  // Everyone reports events; in realtime every paced service reads the leader's announced
  // start from them.
  std::vector<std::string> event_writers = all;
  event_writers.push_back(orchestrator);
  std::vector<std::string> event_readers = {logger, orchestrator};
  if (realtime) event_readers.insert(event_readers.end(), paced.begin(), paced.end());
  add_topic("ServiceEvent", "armada::ServiceEvent", topic_kind::durable, false, event_writers, event_readers);
  // The logger's progress paces lockstep runs and tells restarted services where the run is.
  std::vector<std::string> progress_readers = paced;
  progress_readers.push_back(orchestrator);
  add_topic("RunProgress", "armada::ServiceEvent", topic_kind::durable, false, {logger}, progress_readers);
  if (realtime) add_topic("LoopTiming", "armada::LoopTiming", topic_kind::report, false, paced, {logger});
  add_topic("ServiceReport", "armada::ServiceReport", topic_kind::report, false, all, {logger});
  if (faults) {  // every follower's links and every faulty torque link (its plant's)
    std::vector<std::string> receivers;
    for (int i = 1; i <= N; ++i) {
      receivers.push_back(follower(i));
      if (f.torque_faults(i)) receivers.push_back(plant(i));
    }
    add_topic("LinkStats", "armada::LinkStats", topic_kind::report, false, receivers, {logger});
    add_topic("LinkFaultLog", "armada::LinkFaultLog", topic_kind::log, false, receivers, {logger});
  }
  for (int j = 1; j <= N; ++j) {
    const std::string n = std::string("_").append(std::to_string(j));
    std::vector<std::string> listeners;
    for (int i = 1; i <= N; ++i)
      if (i != j && f.listens(i, j)) listeners.push_back(follower(i));
    add_topic("JointState" + n, "armada::JointState", topic_kind::state, true, {plant(j)}, {logger, follower(j)});
    add_topic("EndEffectorState" + n, "armada::EndEffectorState", topic_kind::state, true, {plant(j)}, with_logger(listeners));
    add_topic("TorqueCommand" + n, "armada::TorqueCommand", topic_kind::state, true, {follower(j)}, {logger, plant(j)});
    add_topic("ControllerDiagnostics" + n, "armada::ControllerDiagnostics", topic_kind::state, false, {follower(j)}, {logger});
    if (observer)
      add_topic("LeaderEstimate" + n, "armada::LeaderState", topic_kind::state, true, {follower(j)}, with_logger(listeners));
  }

  // Services: inputs (with the peer that writes them and whether lockstep waits) and outputs.
  std::vector<std::string> services = all;
  services.push_back(orchestrator);
  for (const std::string& s : services) {
    service_entry e{s, {}, {}};
    for (const topic_entry& t : topics_) {
      if (std::find(t.writers.begin(), t.writers.end(), s) != t.writers.end()) e.outputs.push_back(t.name);
      if (std::find(t.readers.begin(), t.readers.end(), s) == t.readers.end()) continue;
      // Per-step inputs are waited for in lockstep (the logger waits for the stepped ones
      // it records per step: leader, joints, end effectors, torques; not the estimates).
      const bool waits = t.kind == topic_kind::state && t.stepped &&
                         (s != logger || !(t.name.rfind("LeaderEstimate", 0) == 0));
      for (const std::string& w : t.writers) e.inputs.push_back({t.name, w, waits});
    }
    services_.push_back(std::move(e));
  }
}

const topic_entry& catalog::topic(const std::string& name) const {
  for (const auto& t : topics_)
    if (t.name == name) return t;
  throw std::out_of_range("the catalog has no topic " + name);
}

const topic_entry* catalog::find_topic(const std::string& name) const {
  for (const auto& t : topics_)
    if (t.name == name) return &t;
  return nullptr;
}

const service_entry& catalog::service(const std::string& name) const {
  for (const auto& s : services_)
    if (s.name == name) return s;
  throw std::out_of_range("the catalog has no service " + name);
}

bool catalog::reads(const std::string& service, const std::string& topic) const {
  const auto& r = this->topic(topic).readers;
  return std::find(r.begin(), r.end(), service) != r.end();
}

std::string catalog::json() const {
  nlohmann::ordered_json j;
  j["services"] = nlohmann::ordered_json::array();
  for (const auto& s : services_) {
    nlohmann::ordered_json e;
    e["name"] = s.name;
    e["inputs"] = nlohmann::ordered_json::array();
    for (const auto& in : s.inputs) e["inputs"].push_back({{"topic", in.topic}, {"peer", in.peer}, {"waits", in.waits}});
    e["outputs"] = s.outputs;
    j["services"].push_back(e);
  }
  j["topics"] = nlohmann::ordered_json::array();
  for (const auto& t : topics_)
    j["topics"].push_back({{"name", t.name},
                           {"type", t.type},
                           {"kind", kind_name(t.kind)},
                           {"stepped", t.stepped},
                           {"writers", t.writers},
                           {"readers", t.readers}});
  return j.dump(2);
}

std::string catalog::markdown() const {
  std::string out = "| topic | type | written by | read by |\n|---|---|---|---|\n";
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  for (const auto& t : topics_) out += "| " + t.name + " | " + t.type + " | " + list(t.writers) + " | " + list(t.readers) + " |\n";
  return out;
}

}  // namespace armada::svc
