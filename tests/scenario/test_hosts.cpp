// The deployment keys of a scenario (hosts, dds, security) as the parser reads them; the
// Cyclone configuration made from them: tests/services/test_hosts.cpp.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "armada/scenario.hpp"

namespace armada {
namespace {

std::string minimal_with(const std::string& extra) {
  std::ifstream in(std::string(ARMADA_SOURCE_DIR) + "/tests/scenarios/good-minimal.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str() + extra;
}

TEST(Hosts, NoSectionMeansLocalhostOnly) {
  const scenario sc = parse_scenario(minimal_with(""), "/x/min.yaml");
  EXPECT_TRUE(sc.deploy.hosts.empty());
  EXPECT_FALSE(sc.deploy.dds.multicast);
  EXPECT_TRUE(sc.deploy.security.dir.empty());
}

TEST(Hosts, ParsesHostsDdsAndSecurity) {
  const scenario sc = parse_scenario(minimal_with(R"(
hosts:
  - {name: a, address: 10.0.0.1, services: [leader, topology, logger]}
  - {name: b, address: 10.0.0.2, interface: eth1, services: [plant-1, follower-1, plant-2, follower-2]}
dds: {multicast: true, domain: 7, config: my.xml}
security: {dir: certs}
)"),
                                     "/etc/armada/min.yaml");
  const deployment& d = sc.deploy;
  ASSERT_EQ(d.hosts.size(), 2u);
  EXPECT_EQ(d.hosts[1].interface, "eth1");
  EXPECT_EQ(d.host_of("follower-2")->name, "b");
  EXPECT_EQ(d.find("a")->address, "10.0.0.1");
  EXPECT_EQ(d.find("c"), nullptr);
  EXPECT_TRUE(d.dds.multicast);
  EXPECT_EQ(*d.dds.domain, 7);
  EXPECT_EQ(d.dds.config, "/etc/armada/my.xml");  // relative to the scenario's folder
  EXPECT_EQ(d.security.dir, "/etc/armada/certs");
}

}  // namespace
}  // namespace armada
