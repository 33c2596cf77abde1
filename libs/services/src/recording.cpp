#include "recording.hpp"

#include <fmt/format.h>

#include <sstream>

#include "armada/idl_text.h"

namespace armada::svc {

namespace {

std::uint64_t wall_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

std::string matrix_text(const Eigen::MatrixXd& m) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    o << (i ? ", [" : "[");
    for (Eigen::Index j = 0; j < m.cols(); ++j) o << (j ? ", " : "") << m(i, j);
    o << "]";
  }
  o << "]";
  return o.str();
}

std::string vector_text(const Eigen::VectorXd& v) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v(i);
  o << "]";
  return o.str();
}

}  // namespace

run_recording::run_recording(const std::filesystem::path& file, const run_context& ctx,
                             const record::writer_options& options)
    : file_name_(file.filename().string()), writer_(file.string(), options) {
  const scenario& sc = ctx.sc();
  const service_options& o = ctx.options();
  writer_.metadata("armada.run", {{"run_id", std::to_string(o.run_id)},
                                  {"domain", std::to_string(o.domain)},
                                  {"partition", partition_of(o)},
                                  {"representation", dds::to_string(representation_of(sc))},
                                  {"scenario_name", sc.name},
                                  {"scenario_file", sc.file},
                                  {"seed", std::to_string(sc.seed)},
                                  {"mode", to_string(sc.mode)},
                                  {"realtime_factor", fmt::format("{}", sc.realtime_factor)},
                                  {"step_ns", std::to_string(sc.sim.step.ns())},
                                  {"duration_ns", std::to_string(sc.sim.duration.ns())},
                                  {"followers", std::to_string(sc.sim.followers.size())},
                                  {"log_time", "simulated time of the sample [ns]"},
                                  {"publish_time", "wall time the logger took the sample from DDS [ns since the Unix epoch]"}});
  // Topology versions as the scenario defines them (the NeighbourList messages the
  // topology service published are recorded too).
  writer_.metadata("armada.topology.v1", {{"from_step", "0"},
                                          {"adjacency", matrix_text(sc.sim.adjacency)},
                                          {"leader_weights", vector_text(sc.sim.leader_weights)}});
  for (std::size_t v = 0; v < sc.sim.graph_changes.size(); ++v) {
    const graph_change& c = sc.sim.graph_changes[v];
    writer_.metadata("armada.topology.v" + std::to_string(v + 2),
                     {{"from_step", std::to_string(c.at / sc.sim.step)},
                      {"adjacency", matrix_text(c.adjacency)},
                      {"leader_weights", vector_text(c.leader_weights)}});
  }
  const auto* text = reinterpret_cast<const std::byte*>(sc.text.data());
  writer_.attach("scenario.yaml", "application/yaml", 0, wall_ns(), std::span<const std::byte>(text, sc.text.size()));
  const std::string idl = armada_idl_text();
  writer_.attach("armada.idl", "text/plain", 0, wall_ns(),
                 std::span<const std::byte>(reinterpret_cast<const std::byte*>(idl.data()), idl.size()));
  channel_metadata_ = {{"partition", partition_of(o)}, {"run_id", std::to_string(o.run_id)}};
}

std::uint16_t run_recording::channel_for(const std::string& topic, std::string_view type, bool stepped) {
  const std::string type_name = "armada::" + std::string(type);
  auto s = schemas_.find(type_name);
  if (s == schemas_.end()) s = schemas_.emplace(type_name, writer_.add_schema(type_name, "omgidl", armada_idl_text())).first;
  auto meta = channel_metadata_;
  meta["dds_topic"] = topic;
  meta["dds_type"] = type_name;
  const std::uint16_t id = writer_.add_channel(s->second, topic, "cdr", meta);
  channel_state& c = channels_[id];
  c.topic = topic;
  c.stepped = stepped;
  return id;
}

void run_recording::record(std::uint16_t channel, const armada_SampleHeader& h, std::span<const std::byte> cdr) {
  channel_state& c = channels_.at(channel);
  recorded_stream& r = c.by_sender[h.sender_id];
  if (r.received++ == 0) {
    r.topic = c.topic;
    r.sender_id = h.sender_id;
    r.first_step = r.last_step = h.step;
  } else {
    if (c.stepped && h.step > r.last_step + 1) r.gaps += h.step - r.last_step - 1;
    r.last_step = std::max(r.last_step, h.step);
  }
  writer_.write(channel, c.sequence++, static_cast<std::uint64_t>(std::max<std::int64_t>(0, h.t_ns)), wall_ns(), cdr);
  ++r.recorded;
}

recording_info run_recording::info() const {
  recording_info info{file_name_, {}};
  for (const auto& [id, c] : channels_)
    for (const auto& [sender, r] : c.by_sender) info.streams.push_back(r);
  return info;
}

void run_recording::finish() {
  if (finished_) return;
  finished_ = true;
  std::map<std::string, std::string> counts;
  for (const recorded_stream& r : info().streams)
    counts[r.topic + "/" + std::to_string(r.sender_id)] =
        fmt::format("received={} recorded={} gaps={} first_step={} last_step={}", r.received, r.recorded, r.gaps,
                    r.first_step, r.last_step);
  writer_.metadata("armada.recording", counts);
  writer_.close();
}

}  // namespace armada::svc
