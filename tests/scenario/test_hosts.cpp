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

TEST(Hosts, DdsRepresentationIsXcdr2UnlessSetAndRefusesOtherValuesNamingTheField) {
  EXPECT_EQ(parse_scenario(minimal_with(""), "/x/min.yaml").deploy.dds.representation, dds_representation::xcdr2);
  EXPECT_EQ(parse_scenario(minimal_with("dds: {representation: xcdr2}\n"), "/x/min.yaml").deploy.dds.representation,
            dds_representation::xcdr2);
  EXPECT_EQ(parse_scenario(minimal_with("dds: {representation: xcdr1}\n"), "/x/min.yaml").deploy.dds.representation,
            dds_representation::xcdr1);
  try {
    static_cast<void>(parse_scenario(minimal_with("dds:\n  representation: XCDR1\n"), "/x/min.yaml"));
    FAIL() << "accepted";
  } catch (const scenario_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/x/min.yaml:"), std::string::npos) << what;  // FILE:LINE:COL
    EXPECT_NE(what.find("dds.representation"), std::string::npos) << what;
    EXPECT_NE(what.find("must be one of: xcdr2, xcdr1 (got 'XCDR1')"), std::string::npos) << what;
  }
}

TEST(Hosts, DdsRepresentationCanBeSetOnTheCommandLine) {
  const std::string paper = std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml";
  const scenario sc = load_scenario(paper, std::nullopt, builtin_plant_registry(), {"dds.representation=xcdr1"});
  EXPECT_EQ(sc.deploy.dds.representation, dds_representation::xcdr1);
  try {
    static_cast<void>(load_scenario(paper, std::nullopt, builtin_plant_registry(), {"dds.representation=cdr"}));
    FAIL() << "accepted";
  } catch (const scenario_error& e) {
    EXPECT_NE(std::string(e.what()).find("must be one of: xcdr2, xcdr1 (got 'cdr')"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace armada
