#pragma once
/// Participant, publisher and subscriber handles.
#include "armada/dds/config.hpp"
#include "armada/dds/entity.hpp"
#include "armada/dds/qos.hpp"

#include <dds/dds.h>

#include <string>

namespace armada::dds {

/// A domain participant. Call order: create the `domain` (or set CYCLONEDDS_URI),
/// then participants, then topics, publishers/subscribers, writers/readers.
class participant : public entity {
public:
  /// Joins domain `id`. Refuses (throws `armada::dds::error`, PRECONDITION_NOT_MET)
  /// to run on Cyclone's built-in defaults: a `domain` object for `id` must exist,
  /// or CYCLONEDDS_URI must be set. Throws `armada::dds::error` on DDS failures.
  /// Its data representation is that of the `domain` object for `id` (xcdr2 without one).
  explicit participant(dds_domainid_t id);
  participant(dds_domainid_t id, const qos& q);
  explicit participant(const domain& d) : participant(d.id(), d.representation()) {}
  /// With data representation `r`, whatever the domain's.
  participant(dds_domainid_t id, data_representation r);

  [[nodiscard]] dds_domainid_t domain_id() const;
  /// The representation of every topic made in this participant (`topic<T>`).
  [[nodiscard]] data_representation representation() const noexcept { return representation_; }

private:
  data_representation representation_ = data_representation::xcdr2;
};

/// A publisher, usually scoped to one partition.
class publisher : public entity {
public:
  /// In partition `partition` ("" is the default partition). Throws `armada::dds::error`.
  explicit publisher(const participant& pp, const std::string& partition = {});
  /// With full QoS (e.g. several partitions). Throws `armada::dds::error`.
  publisher(const participant& pp, const qos& q);
};

/// A subscriber, usually scoped to one partition.
class subscriber : public entity {
public:
  /// In partition `partition` ("" is the default partition). Throws `armada::dds::error`.
  explicit subscriber(const participant& pp, const std::string& partition = {});
  /// With full QoS (e.g. several partitions). Throws `armada::dds::error`.
  subscriber(const participant& pp, const qos& q);
};

}  // namespace armada::dds
