#pragma once
/// Every sample the fault model delayed or dropped on a follower's links (or a plant's
/// torque link), published in batches (LinkFaultLog) for the recording, next to the data
/// it concerns; and the links' counts at the end of the run (LinkStats).
#include <optional>
#include <vector>

#include "armada/nodes.hpp"
#include "armada/services/wire.hpp"

namespace armada::svc {

class fault_log {
public:
  /// `on`: the scenario has faults (else nothing is written).
  fault_log(run_context& ctx, std::uint32_t id, bool on) : ctx_(&ctx), id_(id) {
    if (!on) return;
    w_.emplace(ctx, topics::fault_log);
    stats_writer_.emplace(ctx, topics::link_stats);
  }
  /// Writers to match before the first step (none without faults).
  const out_port<armada_LinkFaultLog>* writer() const { return w_ ? &*w_ : nullptr; }

  void note(std::span<const link_offer> offers, std::int64_t k) {
    if (!w_) return;
    for (const auto& o : offers) {
      if (o.outcome.delay_steps && *o.outcome.delay_steps == 0) continue;
      steps_.push_back(static_cast<std::uint64_t>(o.sent));
      from_.push_back(o.from);
      delay_.push_back(o.outcome.delay_steps ? static_cast<std::int32_t>(*o.outcome.delay_steps) : (o.outcome.cut ? -2 : -1));
      stream_.push_back(stream_of(o.kind));
    }
    if (steps_.size() >= 8192 - 64) flush(k);
  }
  /// The LinkFaultLog stream code of a link kind (idl/armada.idl).
  static std::uint8_t stream_of(link_kind k) {
    switch (k) {
      case link_kind::joint: return 1;
      case link_kind::torque: return 2;
      case link_kind::estimate: return 3;
      default: return 0;
    }
  }
  void flush(std::int64_t k) {
    if (!w_ || steps_.empty()) return;
    armada_LinkFaultLog b{};
    b.header = ctx_->header(k);
    b.id = id_;
    dds::borrow(b.sent_step, std::span<const std::uint64_t>(steps_));
    dds::borrow(b.from_id, std::span<const std::uint32_t>(from_));
    dds::borrow(b.delay_steps, std::span<const std::int32_t>(delay_));
    dds::borrow(b.stream, std::span<const std::uint8_t>(stream_));
    w_->write(b);
    steps_.clear();
    from_.clear();
    delay_.clear();
    stream_.clear();
  }

  /// The links' counts for the run's summary (durable: the logger may read it after its
  /// last step), and an event with the number dropped.
  void publish_stats(const std::vector<std::pair<std::string, link_stats>>& links) {
    if (!w_) return;
    std::uint64_t dropped = 0;
    for (const auto& [name, st] : links) {
      armada_LinkStats s{};
      s.header = ctx_->header(ctx_->steps());
      s.id = id_;
      std::snprintf(s.link, sizeof s.link, "%s", name.c_str());
      s.sent = st.sent;
      s.dropped = st.dropped;
      s.cut = st.cut;
      s.delay_steps_total = st.delay_steps_total;
      s.delay_steps_max = st.delay_steps_max;
      s.missing_steps = st.missing_steps;
      stats_writer_->write(s);
      dropped += st.dropped;
    }
    ctx_->event(armada_EVENT_FAULT_INJECTED, fmt::format("{}: the fault model dropped {} samples on its links", ctx_->name(), dropped),
                id_, static_cast<double>(dropped), static_cast<std::uint64_t>(ctx_->steps()));
  }

private:
  run_context* ctx_;
  std::uint32_t id_;
  std::optional<out_port<armada_LinkFaultLog>> w_;
  std::optional<out_port<armada_LinkStats>> stats_writer_;
  std::vector<std::uint64_t> steps_;
  std::vector<std::uint32_t> from_;
  std::vector<std::int32_t> delay_;
  std::vector<std::uint8_t> stream_;
};

}  // namespace armada::svc
