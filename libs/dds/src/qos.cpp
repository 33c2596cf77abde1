#include "armada/dds/qos.hpp"

#include <new>
#include <utility>
#include <vector>

namespace armada::dds {
namespace {

dds_qos_t* create_or_throw() {
  dds_qos_t* q = dds_create_qos();
  if (q == nullptr)
    throw std::bad_alloc();
  return q;
}

}  // namespace

dds_duration_t to_dds_duration(std::chrono::nanoseconds d) noexcept {
  return d == infinite ? DDS_INFINITY : static_cast<dds_duration_t>(d.count());
}

qos::qos() : qos_(create_or_throw()) {}

qos::qos(const qos& other) : qos_(create_or_throw()) {
  if (other.qos_ != nullptr)
    static_cast<void>(dds_copy_qos(qos_, other.qos_));
}

qos& qos::operator=(const qos& other) {
  if (this != &other) {
    qos copy(other);
    std::swap(qos_, copy.qos_);
  }
  return *this;
}

// A moved-from qos holds nullptr; dds_delete_qos(nullptr) is a no-op.
qos::qos(qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}

qos& qos::operator=(qos&& other) noexcept {
  std::swap(qos_, other.qos_);
  return *this;
}

qos::~qos() { dds_delete_qos(qos_); }

qos& qos::reliable(std::chrono::nanoseconds max_blocking) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, to_dds_duration(max_blocking));
  return *this;
}

qos& qos::best_effort() {
  dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}

qos& qos::keep_last(std::int32_t depth) {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}

qos& qos::keep_all() {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}

qos& qos::volatile_durability() {
  dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
  return *this;
}

qos& qos::transient_local() {
  dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}

qos& qos::durable_depth(std::int32_t depth) {
  dds_qset_durability_service(qos_, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED);
  return *this;
}

qos& qos::deadline(std::chrono::nanoseconds period) {
  dds_qset_deadline(qos_, to_dds_duration(period));
  return *this;
}

qos& qos::liveliness_automatic(std::chrono::nanoseconds lease) {
  dds_qset_liveliness(qos_, DDS_LIVELINESS_AUTOMATIC, to_dds_duration(lease));
  return *this;
}

qos& qos::liveliness_manual_by_topic(std::chrono::nanoseconds lease) {
  dds_qset_liveliness(qos_, DDS_LIVELINESS_MANUAL_BY_TOPIC, to_dds_duration(lease));
  return *this;
}

qos& qos::lifespan(std::chrono::nanoseconds duration) {
  dds_qset_lifespan(qos_, to_dds_duration(duration));
  return *this;
}

qos& qos::partition(const std::string& name) {
  dds_qset_partition1(qos_, name.c_str());
  return *this;
}

qos& qos::partitions(std::span<const std::string> names) {
  std::vector<const char*> ps;
  ps.reserve(names.size());
  for (const auto& n : names)
    ps.push_back(n.c_str());
  dds_qset_partition(qos_, static_cast<std::uint32_t>(ps.size()), ps.data());
  return *this;
}

qos& qos::resource_limits(std::int32_t max_samples, std::int32_t max_instances,
                          std::int32_t max_samples_per_instance) {
  dds_qset_resource_limits(qos_, max_samples, max_instances, max_samples_per_instance);
  return *this;
}

qos& qos::user_data(std::string_view bytes) {
  dds_qset_userdata(qos_, bytes.data(), bytes.size());
  return *this;
}

}  // namespace armada::dds
