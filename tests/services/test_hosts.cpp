// The Cyclone configuration made from a scenario's deployment keys (hosts, dds, security),
// the fast-repair insertion and the derived run id; the keys themselves:
// tests/scenario/test_hosts.cpp.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "armada/scenario.hpp"
#include "armada/services/cyclone_config.hpp"
#include "armada/services/orchestrator.hpp"

namespace armada {
namespace {

std::string minimal_with(const std::string& extra) {
  std::ifstream in(std::string(ARMADA_SOURCE_DIR) + "/tests/scenarios/good-minimal.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str() + extra;
}

TEST(Hosts, GeneratedConfigHasEveryPeerAndRoomForTheBusiestHost) {
  const scenario sc = parse_scenario(minimal_with(R"(
hosts:
  - {name: a, address: 10.0.0.1, services: [leader, topology, logger]}
  - {name: b, address: 10.0.0.2, services: [plant-1, follower-1, plant-2, follower-2]}
)"),
                                     "min.yaml");
  svc::host_config_options o;
  o.lease = 1.5;
  const std::string xml = svc::host_config_xml(sc.deploy, sc.deploy.hosts[0], o);
  EXPECT_NE(xml.find("<NetworkInterface address=\"10.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer address=\"10.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer address=\"10.0.0.2\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<LeaseDuration>1500ms</LeaseDuration>"), std::string::npos);
  EXPECT_GE(svc::max_participant_index(sc.deploy), 4 + 1);  // 4 services + the launcher on b
  EXPECT_NE(xml.find("<MaxAutoParticipantIndex>" + std::to_string(svc::max_participant_index(sc.deploy))), std::string::npos);
  EXPECT_EQ(xml.find("<Security>"), std::string::npos);
  o.security_dir = "/s";
  const std::string sec = svc::host_config_xml(sc.deploy, sc.deploy.hosts[1], o);
  EXPECT_NE(sec.find("<IdentityCertificate>file:/s/${ARMADA_SERVICE}/cert.pem</IdentityCertificate>"), std::string::npos);
  EXPECT_NE(sec.find("<Governance>file:/s/governance.p7s</Governance>"), std::string::npos);
}

TEST(Hosts, FastRepairIsAddedOnceAndKeepsExistingInternalSettings) {
  const std::string bare = "<CycloneDDS><Domain id=\"any\"></Domain></CycloneDDS>";
  const std::string once = svc::with_fast_repair(bare);
  EXPECT_NE(once.find("<HeartbeatInterval>5ms</HeartbeatInterval>"), std::string::npos);
  EXPECT_EQ(svc::with_fast_repair(once), once);
  const std::string own = "<CycloneDDS><Domain id=\"any\"><Internal><Watermarks><WhcHigh>3MB</WhcHigh></Watermarks></Internal></Domain></CycloneDDS>";
  const std::string merged = svc::with_fast_repair(own);
  EXPECT_NE(merged.find("<NackDelay>1ms</NackDelay>"), std::string::npos);
  EXPECT_NE(merged.find("<WhcHigh>3MB</WhcHigh>"), std::string::npos);
  EXPECT_EQ(merged.find("1MB"), std::string::npos);  // its own watermark stays
  EXPECT_EQ(merged.find("<Internal>", merged.find("<Internal>") + 1), std::string::npos);
}

TEST(Hosts, DerivedRunIdDependsOnTextAndOverridesOnly) {
  svc::run_command_options a, b;
  EXPECT_EQ(svc::derived_run_id("text", a), svc::derived_run_id("text", b));
  b.duration = 5.0;
  EXPECT_NE(svc::derived_run_id("text", a), svc::derived_run_id("text", b));
  EXPECT_NE(svc::derived_run_id("text", a), svc::derived_run_id("text2", a));
  EXPECT_LT(svc::derived_run_id("text", a), std::uint64_t{1} << 62);
  EXPECT_GT(svc::derived_run_id("text", a), 0u);
}

}  // namespace
}  // namespace armada
