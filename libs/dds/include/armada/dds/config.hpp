#pragma once
/// Cyclone DDS configuration for isolated runs on one host, and the domain handle
/// that applies it.
#include "armada/dds/entity.hpp"

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace armada::dds {

/// Options of `loopback_config_xml`.
struct loopback_options {
  /// Highest participant index; a host holds at most this + 1 participants per domain.
  std::uint32_t max_auto_participant_index = 30;
  /// Participant lease (Discovery/LeaseDuration): how soon a killed peer process is
  /// noticed. Unset: Cyclone's default (10 s).
  std::optional<std::chrono::milliseconds> lease_duration;
  /// Internal/WriteBatch: writes are queued and sent together (several samples per
  /// datagram) on `writer_base::flush` or when the queue is full. For bulk publishers;
  /// it delays every sample until the flush.
  bool write_batch = false;
  /// Unacknowledged bytes a reliable writer holds before a write blocks (Cyclone
  /// Internal/Watermarks/WhcHigh, fixed; Cyclone's default adapts from 30 kB to 500 kB,
  /// and 30 kB let a briefly lagging reader deadlock lockstep writers; 16 MB cost ~25%
  /// of the lockstep step time in bench/dds_lockstep.py, 1 MB nothing measurable).
  std::size_t whc_high_bytes = 1u << 20;
};

/// A Cyclone XML configuration for local runs: interface 127.0.0.1, no multicast,
/// automatic participant index, unicast discovery to peer 127.0.0.1. It applies to
/// any domain id (`<Domain id="any">`).
[[nodiscard]] std::string loopback_config_xml(const loopback_options& options = {});

/// Sets CYCLONEDDS_URI to `config` (XML or file URIs) for participants created
/// later on domains without an explicit `domain` object, in this process and its
/// children. Call it before the first participant; it mutates the environment and
/// is not thread-safe. Prefer `domain`, which needs no environment change.
/// Throws `armada::dds::error` when setenv fails.
void set_config_env(const std::string& config);

/// The data representation of a participant's topics, chosen before any topic is made (a
/// topic name with two descriptors in one participant fails with INCONSISTENT_POLICY).
///   xcdr2: the types' own descriptors (armada's topic types are @appendable, which Cyclone
///          0.10 encodes in XCDR2 only);
///   xcdr1: the types' XCDR1 descriptors (`topic_traits<T>::xcdr1_descriptor`: armada.idl
///          with @appendable turned @final, the same C structs and type names), for peers
///          that speak only XCDR1 (Fast DDS 2.x). Such a participant matches only peers of
///          the same representation (Cyclone: incompatible QoS, policy 24 or 25, otherwise).
enum class data_representation { xcdr2, xcdr1 };

/// "xcdr2" / "xcdr1".
[[nodiscard]] const char* to_string(data_representation r) noexcept;

/// A DDS domain created with an explicit configuration (`dds_create_domain`), so
/// no participant on it falls back to Cyclone's defaults (multicast on the external
/// interface). Create it before any participant of that id; participants created
/// on the id afterwards use it. Deleting it deletes those participants as well.
class domain : public entity {
public:
  /// `id` in 0..232. `config` is XML (see `loopback_config_xml`) or file URIs.
  /// `representation`: that of every participant made on `id` in this process while the
  /// domain exists (`participant::representation`).
  /// Throws `armada::dds::error` (PRECONDITION_NOT_MET if the domain exists already,
  /// e.g. implicitly from an earlier participant; BAD_PARAMETER for a bad id).
  domain(dds_domainid_t id, const std::string& config,
         data_representation representation = data_representation::xcdr2);
  domain(domain&& other) noexcept;
  domain& operator=(domain&& other) noexcept;
  ~domain();

  [[nodiscard]] dds_domainid_t id() const noexcept { return id_; }
  [[nodiscard]] data_representation representation() const noexcept { return representation_; }

  /// True while a `domain` object for `id` exists in this process.
  [[nodiscard]] static bool configured(dds_domainid_t id) noexcept;
  /// The representation of the `domain` object for `id`; xcdr2 when there is none.
  [[nodiscard]] static data_representation representation_of(dds_domainid_t id) noexcept;

private:
  void unregister() noexcept;
  dds_domainid_t id_ = DDS_DOMAIN_DEFAULT;
  data_representation representation_ = data_representation::xcdr2;
};

}  // namespace armada::dds
