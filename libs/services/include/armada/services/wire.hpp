#pragma once
/// Between DDS samples and core types: vectors, step-indexed queues, and the checks that
/// keep bad data off the controller (wrong run, unknown sender, wrong dimension, NaN or
/// Inf, a step that goes backwards). Rejected samples are counted per reason.
#include <Eigen/Core>
#include <algorithm>
#include <cstring>
#include <string_view>
#include <vector>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>

#include <spdlog/spdlog.h>

#include "armada/dds/dds.hpp"
#include "armada/services/context.hpp"

namespace armada::svc {

/// A joint- or task-space vector without heap storage (services handle n <= 16).
using small_vector = joint_vector;

inline void borrow(armada_Vector& seq, const double* data, Eigen::Index n) {
  dds::borrow(seq, std::span<const double>(data, static_cast<std::size_t>(n)));
}
template <class V>
void borrow(armada_Vector& seq, const V& v) { borrow(seq, v.data(), v.size()); }
inline void borrow(armada_ParamVector& seq, const Eigen::VectorXd& v) {
  dds::borrow(seq, std::span<const double>(v.data(), static_cast<std::size_t>(v.size())));
}
/// A name into an IDL ParamName (string<64>): at most 64 bytes, NUL-terminated.
inline void copy_name(armada_ParamName& dst, std::string_view name) {
  const std::size_t n = std::min(name.size(), sizeof(armada_ParamName) - 1);
  std::memcpy(dst, name.data(), n);
  dst[n] = '\0';
}
inline Eigen::Map<const Eigen::VectorXd> as_eigen(const armada_Vector& s) {
  return {s._buffer, static_cast<Eigen::Index>(s._length)};
}
inline bool all_finite(const armada_Vector& s) {
  for (std::uint32_t i = 0; i < s._length; ++i)
    if (!std::isfinite(s._buffer[i])) return false;
  return true;
}

enum class reject { other_run, unknown_sender, wrong_dimension, not_finite, step_backwards, duplicate_step };
inline constexpr std::array<const char*, 6> reject_names{"other_run", "unknown_sender", "wrong_dimension",
                                                         "not_finite", "step_backwards", "duplicate_step"};

struct reject_counts {
  std::array<std::uint64_t, 6> n{};
  std::uint64_t total() const {
    std::uint64_t t = 0;
    for (auto v : n) t += v;
    return t;
  }
};

/// A reader of one topic with header checks. `drain(handler)` takes every sample; the
/// header is checked (run id, step order per sender), then `handler(sample)` checks the
/// payload and stores it, returning a reason to reject or nothing.
template <dds::topic_type T>
class inbox {
public:
  /// A reader of `t` (robot `robot`'s) as the catalog lists it for this service, with the
  /// topic's QoS. `ordered`: samples of one instance (sender, key) must come with
  /// increasing steps (not so for events, whose step is only informative).
  inbox(run_context& ctx, const topic_def<T>& t, int robot, std::string name, std::size_t capacity = 64, bool ordered = true)
      : ctx_(&ctx),
        name_(std::move(name)),
        topic_(t.name(robot)),
        reader_(ctx.sub(), ctx.topic(t, robot), ctx.make_reader_qos(t, robot)),
        buf_(capacity),
        ordered_(ordered) {}

  /// Called with every valid sample and its wire bytes before any check (a recorder
  /// keeps everything, rejected samples too). Set it before the first drain.
  using tap_fn = std::function<void(const T&, std::span<const std::byte>)>;
  void record_to(tap_fn tap) { tap_ = std::move(tap); }

  /// Watches the reader (run_context::watch): its incidents are reported, and drain()
  /// takes only after data arrived since the last drain. `step_input`: a step may wait for
  /// its data (see run_context::watch); else its arrival never runs a step on the spot.
  void watch(const std::string& what, const std::string& peer = {}, bool step_input = true) {
    ctx_->watch(reader_, what, peer, &pending_, step_input);
    watched_ = true;
  }

  template <class Handler>
  std::size_t drain(Handler&& handler) {
    if (watched_ && !pending_.exchange(false)) return 0;  // nothing arrived since the last drain
    std::size_t accepted = 0;
    while (true) {
      const std::size_t got = tap_ ? reader_.take_serialized(buf_) : reader_.take(buf_);
      for (std::size_t i = 0; i < got; ++i) {
        if (!buf_.valid(i)) continue;
        const T& s = buf_[i];
        ++received_;
        ++ctx_->intake().received;
        if (tap_) tap_(s, buf_.serialized(i));
        std::optional<reject> why;
        const std::uint64_t instance = (std::uint64_t{s.header.sender_id} << 32) | key_of(s);
        if (s.header.run_id != ctx_->run_id()) why = reject::other_run;
        else if (auto it = last_.find(instance); ordered_ && it != last_.end() && s.header.step <= it->second)
          why = s.header.step < it->second ? reject::step_backwards : reject::duplicate_step;
        if (!why) why = handler(s);
        if (why) {
          note(*why, s.header);
        } else {
          last_[instance] = s.header.step;
          ++accepted;
        }
      }
      if (got < buf_.capacity()) break;
    }
    return accepted;
  }

  dds::reader<T>& reader() { return reader_; }
  const reject_counts& rejected() const { return rejected_; }
  std::uint64_t received() const { return received_; }
  const std::string& name() const { return name_; }
  /// The DDS topic it reads ("JointState_3").
  const std::string& topic() const { return topic_; }

private:
  static std::uint32_t key_of(const T& s) {
    if constexpr (requires { s.id; }) return s.id;
    else return 0;
  }
  void note(reject why, const armada_SampleHeader& h) {
    auto& c = rejected_.n[static_cast<std::size_t>(why)];
    ++c;
    ++ctx_->intake().rejected[static_cast<std::size_t>(why)];
    if (!ordered_) return;  // never report on the events topic itself (it would feed back)
    if (c <= 3 || (c & (c - 1)) == 0) {  // the first three, then at powers of two
      // The event is about the topic's writer (peer), whoever sent the sample: a sample of
      // another run or with another sender id is one of its (or an impostor's).
      const topic_entry* t = ctx_->cat().find_topic(topic_);
      const std::string writer = t && t->writers.size() == 1 ? t->writers.front() : std::string();
      std::string text = fmt::format("rejected {} sample from sender {} (step {}, run {}): {} (count {})", name_, h.sender_id, h.step,
                                     h.run_id, reject_names[static_cast<std::size_t>(why)], c);
      if (why == reject::other_run) text.append(fmt::format("; this run is {}", ctx_->run_id()));
      if (why == reject::unknown_sender && !writer.empty())
        text.append(fmt::format("; {} is written by {} (sender {})", topic_, writer, sender_of(writer)));
      ctx_->event(armada_EVENT_WARNING, text, h.sender_id, static_cast<double>(c), h.step, writer);
    }
  }

  run_context* ctx_;
  std::string name_;
  std::string topic_;
  dds::reader<T> reader_;
  dds::sample_buffer<T> buf_;
  std::map<std::uint64_t, std::uint64_t> last_;  // (sender << 32 | key) -> last step
  tap_fn tap_;
  bool ordered_;
  std::atomic<bool> pending_{true};  // data may have arrived (set by the listener)
  bool watched_ = false;
  reject_counts rejected_;
  std::uint64_t received_ = 0;
};

/// Samples of one sender by step, oldest first.
template <class P>
class step_queue {
public:
  void push(std::uint64_t step, P p) { q_.emplace_back(step, std::move(p)); }
  /// The sample of step k, dropping older ones; null if it has not arrived.
  const P* at(std::uint64_t k) {
    while (!q_.empty() && q_.front().first < k) q_.pop_front();
    return !q_.empty() && q_.front().first == k ? &q_.front().second : nullptr;
  }
  /// The newest sample with step <= k, dropping older ones; null if none.
  const P* at_or_before(std::uint64_t k) {
    while (q_.size() > 1 && q_[1].first <= k) q_.pop_front();
    return !q_.empty() && q_.front().first <= k ? &q_.front().second : nullptr;
  }
  /// The newest sample, dropping the others; null if none.
  const P* latest() {
    while (q_.size() > 1) q_.pop_front();
    return q_.empty() ? nullptr : &q_.front().second;
  }
  /// Whether the sample of step k is held (without dropping anything).
  bool has(std::uint64_t k) const {
    for (const auto& [s, p] : q_) {
      if (s == k) return true;
      if (s > k) return false;
    }
    return false;
  }
  /// Step of the oldest sample held.
  std::optional<std::uint64_t> oldest_step() const {
    return q_.empty() ? std::nullopt : std::optional<std::uint64_t>(q_.front().first);
  }
  std::optional<std::uint64_t> newest_step() const {
    return q_.empty() ? std::nullopt : std::optional<std::uint64_t>(q_.back().first);
  }
  bool empty() const { return q_.empty(); }

private:
  std::deque<std::pair<std::uint64_t, P>> q_;
};

using joint_payload = joint_sample;  // (faults.hpp: the core's, what the links carry)
struct ee_payload {
  Eigen::Vector2d x, xd;
};
using torque_payload = torque_sample;

/// Payload checks shared by the services. They return the reason to reject, if any.
std::optional<reject> check_joint(const armada_JointState& s, int n);
std::optional<reject> check_ee(const armada_EndEffectorState& s);
/// A LeaderState from `sender`: the leader, or follower j for its leader estimate.
std::optional<reject> check_leader(const armada_LeaderState& s, std::uint32_t sender = leader_sender);
std::optional<reject> check_torque(const armada_TorqueCommand& s, int n);

leader_sample to_leader(const armada_LeaderState& s);
joint_payload to_joint(const armada_JointState& s);
ee_payload to_ee(const armada_EndEffectorState& s);
torque_payload to_torque(const armada_TorqueCommand& s);

/// Handlers for inbox::drain: check a sample of robot `id` (topic and key must agree),
/// then queue its payload by step.
inline auto queue_joint(step_queue<joint_payload>& q, std::uint32_t id, int n) {
  return [&q, id, n](const armada_JointState& s) -> std::optional<reject> {
    if (s.id != id) return reject::unknown_sender;
    if (auto r = check_joint(s, n)) return r;
    q.push(s.header.step, to_joint(s));
    return std::nullopt;
  };
}
inline auto queue_ee(step_queue<ee_payload>& q, std::uint32_t id) {
  return [&q, id](const armada_EndEffectorState& s) -> std::optional<reject> {
    if (s.id != id) return reject::unknown_sender;
    if (auto r = check_ee(s)) return r;
    q.push(s.header.step, to_ee(s));
    return std::nullopt;
  };
}
inline auto queue_torque(step_queue<torque_payload>& q, std::uint32_t id, int n) {
  return [&q, id, n](const armada_TorqueCommand& s) -> std::optional<reject> {
    if (s.id != id) return reject::unknown_sender;
    if (auto r = check_torque(s, n)) return r;
    q.push(s.header.step, to_torque(s));
    return std::nullopt;
  };
}
inline auto queue_leader(step_queue<leader_sample>& q, std::uint32_t sender = leader_sender) {
  return [&q, sender](const armada_LeaderState& s) -> std::optional<reject> {
    if (auto r = check_leader(s, sender)) return r;
    q.push(s.header.step, to_leader(s));
    return std::nullopt;
  };
}

}  // namespace armada::svc
