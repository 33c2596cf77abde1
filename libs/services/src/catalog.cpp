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

}  // namespace

int catalog::written_ahead(const std::string& topic) {
  const named_topic t = parse_topic_name(topic);
  return t.topic ? t.topic->written_ahead : 0;
}

int catalog::lag(const std::string& topic, const std::string& reader) {
  const named_topic t = parse_topic_name(topic);
  const auto r = parse_service_id(reader);
  if (!t.topic || !r) return 0;
  const port_decl* p = find_port(ports_of(r->kind), *t.topic, false);
  return p ? p->lag : 0;
}

catalog::catalog(const scenario& sc) {
  const simulation_config& sim = sc.sim;
  features f;
  f.followers = static_cast<int>(sim.followers.size());
  f.observer = f.followers > 0 && sim.followers.front().observer.has_value();
  f.faults = sim.faults.any();
  f.realtime = sc.mode == time_mode::realtime;
  f.lockstep = !f.realtime;
  f.listens = [&sim](int i, int j) { return listens(sim, i, j); };
  f.reads_leader = [&sim](int i) { return reads_leader(sim, i); };
  f.torque_faults = [&sim](int i) { return sim.faults.covers(link_kind::torque, i, i); };
  build(f);
}

catalog catalog::superset(int followers) {
  features f;
  f.followers = followers;
  f.observer = f.faults = f.lockstep = f.realtime = true;
  f.listens = [](int i, int j) { return i != j; };
  f.reads_leader = [](int) { return true; };
  f.torque_faults = [](int) { return true; };
  catalog c;
  c.build(f);
  return c;
}

void catalog::build(const features& f) {
  // Every service of the run and the orchestrator, with its kind's declared ports.
  struct instance {
    std::string name;
    std::span<const port_decl> ports;
    int robot;
  };
  std::vector<instance> all;
  for (const service_id& id : services_of_run(f.followers)) all.push_back({to_string(id), ports_of(id.kind), id.index});
  all.push_back({std::string(orchestrator_name), orchestrator_ports(), 0});

  auto holds = [&f](when c, int i) {
    switch (c) {
      case when::always: return true;
      case when::lockstep: return f.lockstep;
      case when::realtime: return f.realtime;
      case when::observer: return f.observer;
      case when::faults: return f.faults;
      case when::torque_faults: return f.faults && f.torque_faults(i);
      case when::reads_leader: return f.reads_leader(i);
    }
    return false;
  };
  // Whether port p of service s covers the topic of robot j (0: a topic of the run).
  auto covers = [&f](const port_decl& p, const instance& s, int j) {
    if (j == 0) return true;
    switch (p.of) {
      case robots::own: return s.robot == j;
      case robots::heard: return s.robot != j && s.robot > 0 && f.listens(s.robot, j);
      case robots::every: return true;
    }
    return false;
  };
  std::vector<service_entry> entries;
  for (const instance& s : all) entries.push_back({s.name, {}, {}});

  auto add = [&](const topic_info& t, int j) {
    const std::string name = t.name(j);
    topic_entry e{name, "armada::" + std::string(t.type), {}, {}, t.kind(), t.qos, t.stepped};
    std::vector<std::optional<bool>> waits(all.size());  // per reader: whether its step waits
    for (std::size_t n = 0; n < all.size(); ++n) {
      bool writes = false;
      for (const port_decl& p : all[n].ports) {
        if (p.topic != &t || !holds(p.cond, all[n].robot) || !covers(p, all[n], j)) continue;
        if (p.output) writes = true;
        else waits[n] = waits[n].value_or(false) || p.waits;
      }
      if (writes) e.writers.push_back(all[n].name);
      if (waits[n]) e.readers.push_back(all[n].name);
    }
    if (e.writers.empty()) return;  // nobody writes it in this run: not a topic of it
    for (std::size_t n = 0; n < all.size(); ++n) {
      if (std::find(e.writers.begin(), e.writers.end(), all[n].name) != e.writers.end()) entries[n].outputs.push_back(name);
      if (waits[n])
        for (const std::string& w : e.writers) entries[n].inputs.push_back({name, w, *waits[n]});
    }
    topics_.push_back(std::move(e));
  };
  for (const topic_info* t : all_topics)
    if (!t->per_robot) add(*t, 0);
  for (int j = 1; j <= f.followers; ++j)
    for (const topic_info* t : all_topics)
      if (t->per_robot) add(*t, j);
  services_ = std::move(entries);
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

bool catalog::writes(const std::string& service, const std::string& topic) const {
  const topic_entry* t = find_topic(topic);
  return t && std::find(t->writers.begin(), t->writers.end(), service) != t->writers.end();
}

bool catalog::reads(const std::string& service, const std::string& topic) const {
  const topic_entry* t = find_topic(topic);
  return t && std::find(t->readers.begin(), t->readers.end(), service) != t->readers.end();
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
                           {"kind", to_string(t.kind)},
                           {"qos", to_string(t.qos)},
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
