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
  explicit participant(dds_domainid_t id);
  participant(dds_domainid_t id, const qos& q);
  explicit participant(const domain& d) : participant(d.id()) {}

  [[nodiscard]] dds_domainid_t domain_id() const;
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
