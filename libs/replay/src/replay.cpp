#include "armada/replay.hpp"

#include "armada/out_dir.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <ostream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "armada/dds/cdr.hpp"
#include "armada/dds/sequence.hpp"
#include "armada/dds/types.hpp"
#include "armada/record/mcap.hpp"
#include "armada/recorder.hpp"
#include "armada/report/report.hpp"
#include "armada/scenario.hpp"

namespace armada {

namespace {

/// The true dynamic parameters Theta of each follower whose plant is the arm its `links`
/// describe (a builtin plant, or MuJoCo's model generated from them), from the recording's
/// scenario.yaml attachment; none where a model file makes the plant (its parameters are
/// not the scenario's) or the scenario cannot be read. Only the engines' rules are needed
/// (no engine is built or checked here).
std::map<std::uint32_t, Eigen::VectorXd> true_parameters(const std::vector<std::pair<std::string, std::string>>& attachments) {
  std::map<std::uint32_t, Eigen::VectorXd> out;
  for (const auto& [name, text] : attachments) {
    if (name != "scenario.yaml") continue;
    plant_registry rules = builtin_plant_registry();
    rules.add({plant_engine_kind::mujoco, "mujoco", {plant_integrator::rk4, plant_integrator::euler, plant_integrator::implicit}, true, {}, {}});
    try {
      const scenario sc = parse_scenario(text, "scenario.yaml", std::nullopt, rules);
      for (const follower_setup& f : sc.sim.followers)
        if (f.plant.model.empty()) out[static_cast<std::uint32_t>(f.id)] = planar_arm(link_lengths(f.arm), sc.sim.gravity).theta(f.arm);
    } catch (const std::exception&) {
      // a scenario this program cannot read: the report shows no parameter error
    }
  }
  return out;
}

}  // namespace

namespace {

/// A decoded sample of T, freed on destruction.
template <dds::topic_type T>
struct decoded {
  T sample{};
  dds::cdr_decoder<T> decoder;
  decoded() = default;
  decoded(const decoded&) = delete;
  decoded& operator=(const decoded&) = delete;
  ~decoded() { dds_sample_free(&sample, dds::topic_traits<T>::descriptor, DDS_FREE_CONTENTS); }
};

/// Every message of a recording, decoded by its schema name, handed to `f(message, sample)`
/// (f is called with each wire type). Counts what could not be decoded.
class decoding_reader {
public:
  explicit decoding_reader(const std::string& path) : path_(path), reader_(path) {}

  template <class F>
  record::read_result visit(F&& f) {
    decoded<armada_LeaderState> leader;
    decoded<armada_EndEffectorState> ee;
    decoded<armada_JointState> joint;
    decoded<armada_TorqueCommand> torque;
    decoded<armada_NeighbourList> lists;
    decoded<armada_ControllerDiagnostics> diag;
    decoded<armada_ServiceEvent> event;
    decoded<armada_LoopTiming> timing;
    decoded<armada_LinkStats> link;
    decoded<armada_LinkFaultLog> fault_log;
    decoded<armada_ServiceReport> report;
    return reader_.for_each_message([&](const record::message_view& m) {
      const std::string& type = reader_.schemas().at(m.channel->schema_id).name;
      auto go = [&](auto& d) {
        if (d.decoder.decode(m.data, d.sample)) {
          f(m, d.sample);
        } else {
          ++undecodable_;
          if (first_error_.empty()) first_error_ = m.channel->topic + ": " + d.decoder.error();
        }
      };
      if (type == "armada::LeaderState") go(leader);
      else if (type == "armada::EndEffectorState") go(ee);
      else if (type == "armada::JointState") go(joint);
      else if (type == "armada::TorqueCommand") go(torque);
      else if (type == "armada::NeighbourList") go(lists);
      else if (type == "armada::ControllerDiagnostics") go(diag);
      else if (type == "armada::ServiceEvent") go(event);
      else if (type == "armada::LoopTiming") go(timing);
      else if (type == "armada::LinkStats") go(link);
      else if (type == "armada::LinkFaultLog") go(fault_log);
      else if (type == "armada::ServiceReport") go(report);
      else ++unknown_;
    });
  }
  record::mcap_reader& reader() { return reader_; }
  std::uint64_t undecodable() const { return undecodable_; }
  std::uint64_t unknown() const { return unknown_; }
  const std::string& first_error() const { return first_error_; }
  const std::string& path() const { return path_; }

private:
  std::string path_;
  record::mcap_reader reader_;
  std::uint64_t undecodable_ = 0, unknown_ = 0;
  std::string first_error_;
};

/// Says how reading ended (a file cut short by a killed logger is read up to its last
/// complete chunk) and what could not be decoded.
void report_reading(std::ostream& out, const decoding_reader& r, const record::read_result& res) {
  if (!res.complete)
    out << r.path() << ": the file ends early (" << res.stopped_because << "); read " << res.messages
        << " messages up to there\n";
  if (r.undecodable() > 0)
    out << r.path() << ": " << r.undecodable() << " messages could not be decoded (first: " << r.first_error() << ")\n";
  if (r.unknown() > 0) out << r.path() << ": " << r.unknown() << " messages of unknown schemas skipped\n";
}

// ---------------------------------------------------------------------------------------
// CSV export

/// One CSV row, built field by field; a header is built alongside from the first sample.
class csv_row {
public:
  void num(double v) {
    sep();
    append_number(line_, v);
  }
  void integer(std::uint64_t v) {
    sep();
    line_ += std::to_string(v);
  }
  void sinteger(std::int64_t v) {
    sep();
    line_ += std::to_string(v);
  }
  void text(const std::string& s) {
    sep();
    line_ += '"';
    for (char c : s) {
      if (c == '"') line_ += '"';
      line_ += c;
    }
    line_ += '"';
  }
  void empty() { sep(); }
  std::string& line() { return line_; }
  void clear() { line_.clear(); first_ = true; }

private:
  void sep() {
    if (!first_) line_ += ',';
    first_ = false;
  }
  std::string line_;
  bool first_ = true;
};

/// Column names and values of each wire type. Vectors have the width fixed by the topic's
/// first sample; later samples with other widths are padded or cut (and counted).
struct csv_topic {
  std::ofstream file;
  std::vector<std::size_t> widths;  // per vector field, from the first sample
  bool header_done = false;
  std::uint64_t rows = 0, reshaped = 0;
};

struct csv_builder {
  csv_topic& t;
  csv_row& row;
  std::vector<std::string>* names;  // set while building the header
  std::size_t vec_index = 0;

  void col(const char* name) {
    if (names) names->emplace_back(name);
  }
  void vec(const char* name, std::span<const double> v) { named_vec(name, "", v, {}); }
  /// vec(), its columns named `prefix` + the names where the first sample names them other
  /// than "NAME[k]" (else NAME_1, NAME_2, ...).
  void named_vec(const char* name, const char* prefix, std::span<const double> v, const std::vector<std::string>& labels) {
    if (names) {
      t.widths.push_back(v.size());
      bool own = labels.size() == v.size();
      bool plain = true;
      for (std::size_t i = 0; own && i < labels.size(); ++i) plain = plain && labels[i] == std::string(name) + "[" + std::to_string(i) + "]";
      own = own && !plain;
      for (std::size_t i = 1; i <= v.size(); ++i)
        names->push_back(own ? std::string(prefix) + labels[i - 1] : std::string(name) + "_" + std::to_string(i));
    }
    const std::size_t w = t.widths.at(vec_index++);
    if (v.size() != w) ++t.reshaped;
    for (std::size_t i = 0; i < w; ++i) {
      if (i < v.size()) row.num(v[i]);
      else row.empty();
    }
  }
};

void fields(csv_builder& b, const armada_SampleHeader& h) {
  b.col("run_id"), b.row.integer(h.run_id);
  b.col("sender_id"), b.row.integer(h.sender_id);
  b.col("step"), b.row.integer(h.step);
  b.col("t_ns"), b.row.sinteger(h.t_ns);
}
void fields(csv_builder& b, const armada_LeaderState& s) {
  fields(b, s.header);
  b.vec("x_d", dds::view(s.x_d));
  b.vec("xd_dot", dds::view(s.xd_dot));
  b.vec("xd_ddot", dds::view(s.xd_ddot));
}
void fields(csv_builder& b, const armada_EndEffectorState& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.vec("x", dds::view(s.x));
  b.vec("x_dot", dds::view(s.x_dot));
}
void fields(csv_builder& b, const armada_JointState& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.vec("q", dds::view(s.q));
  b.vec("q_dot", dds::view(s.q_dot));
  b.col("diverged"), b.row.integer(s.diverged ? 1 : 0);
}
void fields(csv_builder& b, const armada_TorqueCommand& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.vec("tau", dds::view(s.tau));
  b.col("diverged"), b.row.integer(s.diverged ? 1 : 0);
}
void fields(csv_builder& b, const armada_NeighbourList& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.col("topology_version"), b.row.integer(s.topology_version);
  b.col("from_step"), b.row.integer(s.from_step);
  b.col("version_count"), b.row.integer(s.version_count);
  b.col("leader_weight"), b.row.num(s.leader_weight);
  std::string nbs;
  const auto ids = dds::view(s.neighbour_ids);
  const auto weights = dds::view(s.neighbour_weights);
  for (std::size_t m = 0; m < ids.size(); ++m) {
    if (!nbs.empty()) nbs += ';';
    nbs += std::to_string(ids[m]) + ':';
    if (m < weights.size()) append_number(nbs, weights[m]);
  }
  b.col("neighbours"), b.row.text(nbs);
}
void fields(csv_builder& b, const armada_ControllerDiagnostics& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.col("s_norm"), b.row.num(s.s_norm);
  b.col("sigma_min_J"), b.row.num(s.sigma_min_J);
  b.col("subtask_error_norm"), b.row.num(s.subtask_error_norm);
  b.col("singular"), b.row.integer(s.singular ? 1 : 0);
  b.vec("e", dds::view(s.e));
  // The law's parameters: Theta_hat's as theta_hat_1.. (as always); another law's by its
  // names, param_NAME; then the law's name.
  const std::vector<std::string> names = dds::split_parameter_names(s.parameter_names);
  b.named_vec("theta_hat", "param_", dds::view(s.theta_hat), names);
  b.col("law"), b.row.text(s.law);
}
const char* kind_name(armada_ServiceEventKind k) {
  switch (k) {
    case armada_EVENT_INFO: return "info";
    case armada_EVENT_WARNING: return "warning";
    case armada_EVENT_ERROR: return "error";
    case armada_EVENT_STARTED: return "started";
    case armada_EVENT_STOPPED: return "stopped";
    case armada_EVENT_DEADLINE_MISSED: return "deadline_missed";
    case armada_EVENT_LIVELINESS_CHANGED: return "liveliness_changed";
    case armada_EVENT_TOPOLOGY_CHANGED: return "topology_changed";
    case armada_EVENT_FAULT_INJECTED: return "fault_injected";
    case armada_EVENT_FAULT_CLEARED: return "fault_cleared";
    case armada_EVENT_CRASH_INJECTED: return "crash_injected";
    case armada_EVENT_RESTARTED: return "restarted";
    case armada_EVENT_INPUT_LOST: return "input_lost";
    case armada_EVENT_INPUT_RESUMED: return "input_resumed";
    case armada_EVENT_RESET: return "reset";
  }
  return "unknown";
}
void fields(csv_builder& b, const armada_ServiceEvent& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.col("kind"), b.row.text(kind_name(s.kind));
  b.col("related_id"), b.row.integer(s.related_id);
  b.col("value"), b.row.num(s.value);
  b.col("text"), b.row.text(s.text);
  b.col("service"), b.row.text(s.service);
  b.col("peer"), b.row.text(s.peer);
  b.col("wall_time"), b.row.num(s.wall_time);
}
void fields(csv_builder& b, const armada_LoopTiming& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.col("service"), b.row.text(s.service);
  b.col("ticks"), b.row.integer(s.ticks);
  b.col("lateness_p50_us"), b.row.num(s.lateness_p50_us);
  b.col("lateness_p99_us"), b.row.num(s.lateness_p99_us);
  b.col("lateness_max_us"), b.row.num(s.lateness_max_us);
  b.col("late_inputs"), b.row.integer(s.late_inputs);
  b.col("deadline_missed"), b.row.integer(s.deadline_missed);
}

void fields(csv_builder& b, const armada_LinkStats& s) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.col("link"), b.row.text(s.link);
  b.col("sent"), b.row.integer(s.sent);
  b.col("dropped"), b.row.integer(s.dropped);
  b.col("cut"), b.row.integer(s.cut);
  b.col("delay_steps_total"), b.row.sinteger(s.delay_steps_total);
  b.col("delay_steps_max"), b.row.sinteger(s.delay_steps_max);
  b.col("missing_steps"), b.row.integer(s.missing_steps);
}

void fields(csv_builder& b, const armada_ServiceReport& s) {
  fields(b, s.header);
  b.col("service"), b.row.text(s.service);
  b.col("steps"), b.row.integer(s.steps);
  b.col("received"), b.row.integer(s.received);
  static constexpr const char* columns[6] = {"rejected_other_run",      "rejected_unknown_sender", "rejected_wrong_dimension",
                                             "rejected_not_finite",     "rejected_step_backwards", "rejected_duplicate_step"};
  for (int i = 0; i < 6; ++i) b.col(columns[i]), b.row.integer(s.rejected[i]);
  b.col("inputs_lost"), b.row.integer(s.inputs_lost);
  b.col("inputs_resumed"), b.row.integer(s.inputs_resumed);
  b.col("late_steps"), b.row.integer(s.late_steps);
  b.col("missed_steps"), b.row.integer(s.missed_steps);
  b.col("deadline_missed"), b.row.integer(s.deadline_missed);
}

/// A batch of the fault log is one row per entry (tidy: a sample's fate per row).
std::size_t rows_of(const armada_LinkFaultLog& s) { return s.sent_step._length; }
template <class T>
std::size_t rows_of(const T&) { return 1; }
void fields(csv_builder& b, const armada_LinkFaultLog& s, std::size_t k) {
  fields(b, s.header);
  b.col("id"), b.row.integer(s.id);
  b.col("sent_step"), b.row.integer(s.sent_step._buffer[k]);
  b.col("from_id"), b.row.integer(s.from_id._buffer[k]);
  b.col("delay_steps"), b.row.sinteger(s.delay_steps._buffer[k]);
  b.col("fate"), b.row.text(s.delay_steps._buffer[k] >= 0 ? "delayed" : s.delay_steps._buffer[k] == -2 ? "cut" : "lost");
  // The link's stream (idl/armada.idl; older recordings have none: an end effector, or the leader).
  static constexpr const char* streams[] = {"end_effector", "joint", "torque", "estimate"};
  const std::uint8_t code = k < s.stream._length ? s.stream._buffer[k] : 0;
  b.col("stream"), b.row.text(code == 0 && s.from_id._buffer[k] == 0 ? to_string(link_kind::leader) : code < 4 ? streams[code] : "?");
}
template <class T>
void fields(csv_builder& b, const T& s, std::size_t) { fields(b, s); }

/// Topic names become file names: keep them to a safe alphabet.
std::string file_name_of(const std::string& topic) {
  std::string f;
  for (char c : topic) f += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
  return f.empty() ? std::string("unnamed") : f;
}

}  // namespace

int export_command(const std::string& mcap_path, const std::string& csv_dir, std::ostream& out, bool force) {
  decoding_reader r(mcap_path);
  // The CSV files of an earlier export (one per topic, each starting with the header
  // "log_time_ns,publish_time_ns,") are its outputs; any other file is left alone.
  prepare_out_dir(csv_dir, force, [&csv_dir](const std::string& name) {
    if (name.size() <= 4 || !name.ends_with(".csv")) return false;
    std::ifstream f(std::filesystem::path(csv_dir) / name);
    std::string head;
    std::getline(f, head);
    return head.rfind("log_time_ns,publish_time_ns,", 0) == 0;
  }, "--csv");
  std::map<std::string, csv_topic> topics;
  csv_row row;
  const auto res = r.visit([&](const record::message_view& m, const auto& sample) {
    csv_topic& t = topics[m.channel->topic];
    if (!t.file.is_open()) {
      const auto p = std::filesystem::path(csv_dir) / (file_name_of(m.channel->topic) + ".csv");
      t.file.open(p);
      if (!t.file) throw std::runtime_error(p.string() + ": cannot open for writing");
    }
    for (std::size_t k = 0; k < rows_of(sample); ++k) {
      row.clear();
      std::vector<std::string> names;
      const bool first = !t.header_done;
      csv_builder b{t, row, first ? &names : nullptr};
      b.col("log_time_ns"), row.integer(m.log_time);
      b.col("publish_time_ns"), row.integer(m.publish_time);
      fields(b, sample, k);
      if (first) {
        for (std::size_t i = 0; i < names.size(); ++i) t.file << (i ? "," : "") << names[i];
        t.file << '\n';
        t.header_done = true;
      }
      row.line() += '\n';
      t.file << row.line();
      ++t.rows;
    }
  });
  for (auto& [topic, t] : topics) {
    t.file.close();
    if (!t.file) throw std::runtime_error(csv_dir + ": writing " + file_name_of(topic) + ".csv failed");
    if (t.reshaped > 0)
      out << topic << ": " << t.reshaped << " rows had vectors of another length than the first (padded or cut)\n";
  }
  report_reading(out, r, res);
  out << "exported " << res.messages << " messages of " << topics.size() << " topics to " << csv_dir << "\n";
  return r.undecodable() > 0 ? 1 : 0;
}

// ---------------------------------------------------------------------------------------
// Report

int report_command(const std::string& mcap_path, const std::string& html_path, std::ostream& out) {
  decoding_reader r(mcap_path);
  report::report_data d;
  std::map<std::uint64_t, std::array<double, 4>> leader;  // step -> x_d, xd_dot
  struct robot {
    std::map<std::uint64_t, std::array<double, 5>> ee;  // step -> t, x, x_dot
    std::map<std::uint64_t, std::vector<double>> tau;   // step -> tau
    report::follower_data f;
  };
  std::map<std::uint32_t, robot> robots;
  std::map<std::string, std::string> run_meta;
  auto seconds = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-9; };
  const auto res = r.visit([&]<class T>(const record::message_view& m, const T& s) {
    if constexpr (std::is_same_v<T, armada_LeaderState>) {
      if (m.channel->topic != "LeaderState") return;  // a follower's estimate (LeaderEstimate_i)
      const auto x = dds::view(s.x_d);
      const auto v = dds::view(s.xd_dot);
      if (x.size() >= 2 && v.size() >= 2) {
        leader[s.header.step] = {x[0], x[1], v[0], v[1]};
        d.leader_t.push_back(seconds(s.header.t_ns));
        d.leader_x1.push_back(x[0]);
        d.leader_x2.push_back(x[1]);
      }
    } else if constexpr (std::is_same_v<T, armada_EndEffectorState>) {
      const auto x = dds::view(s.x);
      const auto v = dds::view(s.x_dot);
      if (x.size() >= 2 && v.size() >= 2) robots[s.id].ee[s.header.step] = {seconds(s.header.t_ns), x[0], x[1], v[0], v[1]};
    } else if constexpr (std::is_same_v<T, armada_TorqueCommand>) {
      const auto t = dds::view(s.tau);
      robots[s.id].tau[s.header.step].assign(t.begin(), t.end());
    } else if constexpr (std::is_same_v<T, armada_ControllerDiagnostics>) {
      report::follower_data& f = robots[s.id].f;
      f.t_diag.push_back(seconds(s.header.t_ns));
      const auto th = dds::view(s.theta_hat);
      if (f.law.empty()) f.law = s.law;
      if (f.parameter_names.empty()) f.parameter_names = dds::split_parameter_names(s.parameter_names);
      if (f.theta_hat.size() < th.size()) f.theta_hat.resize(th.size());
      for (std::size_t i = 0; i < th.size(); ++i) f.theta_hat[i].push_back(th[i]);
      f.sigma_min.push_back(s.sigma_min_J);
    } else if constexpr (std::is_same_v<T, armada_ServiceEvent>) {
      const std::string text = s.text;
      if (s.kind == armada_EVENT_INFO && text == "progress") return;  // the logger's pacing ticks
      d.events.push_back({seconds(s.header.t_ns), sender_name(s.header.sender_id), kind_name(s.kind), text});
    }
  });
  for (const auto& [name, values] : r.reader().metadata())
    if (name == "armada.run") run_meta = values;
  d.title = run_meta.count("scenario_name") ? run_meta["scenario_name"] : std::filesystem::path(mcap_path).stem().string();
  d.subtitle = (run_meta.count("mode") ? run_meta["mode"] + " over DDS" : std::string("recording")) +
               (run_meta.count("seed") ? ", seed " + run_meta["seed"] : std::string()) +
               (run_meta.count("run_id") ? ", run " + run_meta["run_id"] : std::string());
  for (const char* key : {"scenario_file", "mode", "seed", "realtime_factor", "followers", "partition"})
    if (run_meta.count(key)) d.facts.emplace_back(key, run_meta[key]);
  d.facts.emplace_back("messages recorded", std::to_string(res.messages));
  d.facts.emplace_back("file", std::filesystem::path(mcap_path).filename().string());
  if (!res.complete) d.notes.push_back("The recording ends early (" + res.stopped_because + "): the figures stop there.");
  if (r.undecodable() > 0) d.notes.push_back(std::to_string(r.undecodable()) + " messages could not be decoded.");
  const std::map<std::uint32_t, Eigen::VectorXd> truth = true_parameters(r.reader().attachments());
  for (auto& [id, rb] : robots) {
    report::follower_data& f = rb.f;
    f.id = static_cast<int>(id);
    if (const auto th = truth.find(id); th != truth.end() && th->second.norm() > 0 && f.estimates_theta() &&
                                        f.theta_hat.size() == static_cast<std::size_t>(th->second.size()))
      for (std::size_t s = 0; s < f.t_diag.size(); ++s) {
        double e2 = 0;
        for (std::size_t c = 0; c < f.theta_hat.size(); ++c) {
          const double d_c = (s < f.theta_hat[c].size() ? f.theta_hat[c][s] : std::nan("")) - th->second[static_cast<Eigen::Index>(c)];
          e2 += d_c * d_c;
        }
        f.theta_error.push_back(std::sqrt(e2) / th->second.norm());
      }
    for (const auto& [k, e] : rb.ee) {
      const auto L = leader.find(k);
      if (L == leader.end()) continue;
      f.t.push_back(e[0]);
      f.x1.push_back(e[1]);
      f.x2.push_back(e[2]);
      f.v1.push_back(e[3]);
      f.v2.push_back(e[4]);
      f.xd1.push_back(L->second[0]);
      f.xd2.push_back(L->second[1]);
      f.vd1.push_back(L->second[2]);
      f.vd2.push_back(L->second[3]);
      f.e_norm.push_back(std::hypot(e[1] - L->second[0], e[2] - L->second[1]));
      // One torque column per joint, aligned with f.t: NaN where a step has no torque
      // (realtime), including the steps before a joint's first torque.
      const auto t = rb.tau.find(k);
      if (t != rb.tau.end() && f.tau.size() < t->second.size())
        f.tau.resize(t->second.size(), std::vector<double>(f.t.size() - 1, std::nan("")));
      for (std::size_t j = 0; j < f.tau.size(); ++j)
        f.tau[j].push_back(t != rb.tau.end() && j < t->second.size() ? t->second[j] : std::nan(""));
    }
    f.t_sigma = f.t_diag;  // sigma_min comes with the diagnostics
    if (!f.t.empty() || !f.t_diag.empty()) d.followers.push_back(std::move(f));
  }
  report::write_html_file(d, html_path);
  report_reading(out, r, res);
  out << "report of " << d.followers.size() << " followers, " << d.events.size() << " events written to " << html_path
      << "\n";
  return r.undecodable() > 0 ? 1 : 0;
}

}  // namespace armada
