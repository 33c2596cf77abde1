#include "logger/live_feed.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "armada/error.hpp"
#include "armada/idl_text.h"
#include "armada/live/server.hpp"
#include "armada/live/snapshot.hpp"
#include "armada/live/stats_json.hpp"

namespace armada::svc {

namespace {

live::status_level level_of(armada_ServiceEventKind k) {
  switch (k) {
    case armada_EVENT_ERROR: return live::status_level::error;
    case armada_EVENT_WARNING:
    case armada_EVENT_DEADLINE_MISSED:
    case armada_EVENT_LIVELINESS_CHANGED:
    case armada_EVENT_INPUT_LOST:
    case armada_EVENT_CRASH_INJECTED: return live::status_level::warning;
    default: return live::status_level::info;
  }
}

live::server_config config_of(const run_context& ctx) {
  const service_options& o = ctx.options();
  live::endpoint e;
  try {
    e = live::parse_endpoint(o.live);
  } catch (const std::invalid_argument& x) {
    throw input_error(std::string("--live ") + x.what());
  }
  live::server_config c;
  c.address = e.address;
  c.port = e.port;
  c.rate_hz = o.live_rate;
  c.name = fmt::format("armada run {}", o.run_id);
  c.metadata = {{"run_id", std::to_string(o.run_id)},
                {"scenario", ctx.sc().file},
                {"mode", to_string(ctx.sc().mode)},
                {"followers", std::to_string(ctx.sc().sim.followers.size())}};
  return c;
}

}  // namespace

live_feed::live_feed(const run_context& ctx) {
  const live::server_config c = config_of(ctx);
  try {
    server_ = std::make_unique<live::server>(c);
  } catch (const std::invalid_argument& x) {
    throw input_error(std::string("--live: ") + x.what());
  }
  if (c.rate_hz > 0) min_gap_ns_ = static_cast<std::int64_t>(1e9 / c.rate_hz);
  snapshot_channel_ = server_->add_json_channel(std::string(live::snapshot_topic), std::string(live::snapshot_schema_name),
                                                std::string(live::snapshot_json_schema()));
  try {
    server_->start();
  } catch (const std::runtime_error& x) {
    throw input_error(std::string("--live ") + ctx.options().live + ": " + x.what());
  }
}

live_feed::~live_feed() = default;

std::uint32_t live_feed::channel_for(const std::string& topic, std::string_view type, bool stepped) {
  live::channel_spec c;
  c.topic = topic;
  c.schema_name = "armada::" + std::string(type);
  c.schema = armada_idl_text();
  c.rate_limited = stepped;
  return server_->add_channel(c);
}

void live_feed::record(std::uint32_t channel, const armada_SampleHeader& h, std::span<const std::byte> cdr) {
  server_->publish(channel, static_cast<std::uint64_t>(std::max<std::int64_t>(0, h.t_ns)), cdr);
}

void live_feed::step(sim_time t, const Eigen::Vector2d& leader, std::span<const step_record> followers) {
  const std::int64_t ns = t.ns();
  // Decimated here too (the server would drop them anyway): no JSON for steps nobody sees.
  if (last_snapshot_ns_ >= 0 && ns >= last_snapshot_ns_ && ns - last_snapshot_ns_ < min_gap_ns_) return;
  last_snapshot_ns_ = ns;
  server_->set_time(static_cast<std::uint64_t>(ns));
  if (server_->subscriber_count(snapshot_channel_) == 0) return;
  xs_.resize(2 * followers.size());
  fs_.resize(followers.size());
  for (std::size_t i = 0; i < followers.size(); ++i) {
    xs_[2 * i] = followers[i].x.x();
    xs_[2 * i + 1] = followers[i].x.y();
    fs_[i].id = static_cast<std::uint32_t>(followers[i].id);
    fs_[i].x = std::span<const double>(&xs_[2 * i], 2);
    fs_[i].e_norm = (followers[i].x - leader).norm();
  }
  const double xd[2] = {leader.x(), leader.y()};
  live::write_json({t.seconds(), std::span<const double>(xd, 2), fs_}, json_);
  server_->publish(snapshot_channel_, static_cast<std::uint64_t>(ns),
                   std::span<const std::byte>(reinterpret_cast<const std::byte*>(json_.data()), json_.size()));
}

void live_feed::event(const logged_event& e) { server_->status(level_of(e.kind), e.service + ": " + e.text); }

std::string live_feed::stats_json() const { return live::to_json(server_->stats()).dump(); }

std::string live_feed::endpoint() const {
  const std::string& a = server_->config().address;
  return (a.find(':') != std::string::npos ? "[" + a + "]" : a) + ":" + std::to_string(server_->port());
}

}  // namespace armada::svc
