#pragma once
/// Cyclone DDS configurations for runs across machines (`armada launch`) and for secured
/// runs, generated from a scenario's deployment (armada/hosts.hpp). See docs/multi-host.md.
#include <string>

#include "armada/hosts.hpp"

namespace armada::svc {

/// Options of `host_config_xml`.
struct host_config_options {
  double lease = 2.0;            ///< Discovery/LeaseDuration [s]
  std::string security_dir;      ///< non-empty: add the <Security> section (see `security_xml`)
};

/// Highest participant index the run's hosts need: the most services on one host, plus
/// the launcher's own participant, plus slack for tools (a rogue, ddsperf). With unicast
/// peers a host holds at most this + 1 participants, and peers probe exactly the indices
/// 0..this, so every host must use the same value (it depends only on the manifest).
int max_participant_index(const deployment& d);

/// The Cyclone XML for host `self` of `d`: its interface (by name, or the one holding its
/// address), multicast on or off (`dds.multicast`), unicast discovery to every host's
/// address, automatic participant index up to `max_participant_index(d)`, the lease, and
/// `fast_repair_xml()`.
std::string host_config_xml(const deployment& d, const host_spec& self, const host_config_options& o);

/// Cyclone's Internal settings for runs over real links or with DDS Security: reliable
/// repair in milliseconds (HeartbeatInterval 5 ms, NackDelay and AckDelay 1 ms, not ~100 ms)
/// and a fixed 1 MB writer-history watermark instead of the adaptive one. Lockstep services
/// write from Cyclone's receive thread, and with the defaults a write could block on
/// acknowledgements until its max_blocking_time: measured as `dds_write: Timeout` in a
/// plant with 5% nftables loss between namespaces, and in secured runs on loopback.
std::string fast_repair_xml();
/// `xml` with `fast_repair_xml()` before its first </Domain>; if it has an <Internal>
/// element already, only the timers and watermarks it lacks are added to it.
std::string with_fast_repair(const std::string& xml);

/// The <Security> element for the files of deploy/security/make-certs.sh in `dir`:
/// identity CA, permissions CA and governance shared; certificate, key and permissions
/// from `dir/${ARMADA_SERVICE}/` (Cyclone expands the variable in each process, and the
/// launcher sets it per service, so one file serves every service of a host).
std::string security_xml(const std::string& dir);

/// `xml` with `security_xml(dir)` inserted before its first </Domain>. Throws
/// input_error if `xml` has no <Domain> element.
std::string with_security(const std::string& xml, const std::string& dir);

}  // namespace armada::svc
