#pragma once
/// The deployment part of a scenario (top-level keys `hosts`, `dds`, `security`): which
/// machine runs which service, and how the DDS configuration for a run across machines is
/// made. Parsed and validated by parse_scenario (libs/scenario/src/hosts.cpp); the schema
/// is documented in docs/multi-host.md.
#include <optional>
#include <string>
#include <vector>

#include "armada/service_kind.hpp"

namespace armada {

/// One machine of a run (`hosts[i]`).
struct host_spec {
  std::string name;                   ///< [A-Za-z0-9_-]+, unique; `armada launch --host NAME`
  std::string address;                ///< IPv4 address the other hosts reach it at (a unicast peer)
  std::string interface;              ///< network interface name; empty: the one holding `address`
  std::vector<std::string> services;  ///< "leader", "topology", "logger", "plant-<i>", "follower-<i>"
  /// How `armada launch` runs them: "single" (one process) or "per-service"; unset: single.
  std::optional<std::string> processes;
  /// `external: true`: armada starts nothing here; the host's services are the user's own
  /// programs (docs/protocol.md), which the other hosts wait for.
  bool external = false;
};

/// `dds.representation`: the data representation of every service's topics. xcdr2: the
/// types as declared (@appendable, XCDR2 in Cyclone 0.10); xcdr1: their @final variant
/// (XCDR1), for peers that speak only XCDR1 (Fast DDS 2.x; docs/protocol.md).
enum class dds_representation { xcdr2, xcdr1 };

/// `dds`: how the generated Cyclone DDS configuration looks (see docs/multi-host.md).
struct dds_deploy_config {
  bool multicast = false;             ///< false: unicast discovery to every host's address only
  std::string interface;              ///< default interface name for hosts without their own
  std::string config;                 ///< a user Cyclone XML file: replaces the generated one (absolute path)
  std::optional<int> domain;          ///< DDS domain id (0..232); unset: derived from the run id
  dds_representation representation = dds_representation::xcdr2;  ///< every service of the run the same
};

/// `security`: DDS Security (authentication, access control, encryption).
struct security_config {
  std::string dir;                    ///< made by deploy/security/make-certs.sh (absolute path); empty: off
};

struct deployment {
  std::vector<host_spec> hosts;       ///< empty: no `hosts` section (everything on localhost)
  dds_deploy_config dds;
  security_config security;

  /// The host called `name`, or nullptr.
  const host_spec* find(const std::string& name) const;
  /// The host that runs `service`, or nullptr.
  const host_spec* host_of(const std::string& service) const;
};

}  // namespace armada
