// The Cyclone configuration made from a scenario's deployment keys (hosts, dds, security),
// the fast-repair insertion and the derived run id; the keys themselves:
// tests/scenario/test_hosts.cpp.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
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

// A host of the manifest may be external (the user's own programs); not all of them.
TEST(Hosts, AnExternalHostIsMarkedAndLaunchingItStartsNothing) {
  const std::string text = minimal_with(R"(
hosts:
  - {name: a, address: 127.0.0.1, services: [leader, topology, logger, plant-1, follower-1, follower-2]}
  - {name: mine, address: 127.0.0.1, services: [plant-2], external: true}
)");
  const scenario sc = parse_scenario(text, "min.yaml");
  EXPECT_FALSE(sc.deploy.hosts[0].external);
  EXPECT_TRUE(sc.deploy.hosts[1].external);
  std::string all = text;
  all.replace(all.find("follower-2]}"), 12, "follower-2], external: true}");
  EXPECT_THROW(parse_scenario(all, "min.yaml"), scenario_error) << "every host external: armada would start nothing";

  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("armada-external-host-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "s.yaml") << text;
  svc::launch_command_options lo;
  lo.run.scenario_path = (dir / "s.yaml").string();
  lo.run.out_dir = (dir / "out").string();
  lo.host = "mine";
  std::ostringstream out;
  EXPECT_EQ(svc::launch_command(lo, out), 0);
  EXPECT_NE(out.str().find("host mine is external: armada starts nothing here. Its services (plant-2)"), std::string::npos) << out.str();
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "external" / "plant-2.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "cyclonedds.xml"));
  std::filesystem::remove_all(dir);
}

TEST(Hosts, ExternalServicesAreServicesOfTheRunEachOnce) {
  const std::vector<std::string> all = service_names(2);
  EXPECT_EQ(svc::checked_external({"plant-2", "", "follower-1"}, all), (std::vector<std::string>{"plant-2", "follower-1"}));
  EXPECT_THROW(svc::checked_external({"plant-3"}, all), input_error);
  EXPECT_THROW(svc::checked_external({"plant-2", "plant-2"}, all), input_error);
  EXPECT_THROW(svc::checked_external(all, all), input_error);
}

TEST(Hosts, ASlurmTaskRunsTheHostOfItsRankAmongTheStartedOnes) {
  const scenario sc = parse_scenario(minimal_with(R"(
hosts:
  - {name: a, address: 127.0.0.1, services: [leader, topology, logger, plant-1]}
  - {name: mine, address: 127.0.0.1, services: [follower-1], external: true}
  - {name: b, address: 127.0.0.1, services: [plant-2, follower-2]}
)"),
                                     "min.yaml");
  std::map<std::string, std::string> vars;
  auto env = [&vars](const char* v) -> std::optional<std::string> {
    const auto it = vars.find(v);
    return it == vars.end() ? std::nullopt : std::optional<std::string>(it->second);
  };
  auto refused = [&](const std::string& part) {
    try {
      svc::host_from_env(sc.deploy, "min.yaml", env);
      ADD_FAILURE() << "not refused; expected: " << part;
    } catch (const input_error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  refused("SLURM_NTASKS is not set: run it as a Slurm task (srun --ntasks=2");
  vars["SLURM_NTASKS"] = "2";
  refused("SLURM_PROCID is not set");
  vars["SLURM_PROCID"] = "0";
  EXPECT_EQ(svc::host_from_env(sc.deploy, "min.yaml", env).name, "a");
  vars["SLURM_PROCID"] = "1";
  EXPECT_EQ(svc::host_from_env(sc.deploy, "min.yaml", env).name, "b") << "the external host is nobody's task";
  vars["SLURM_PROCID"] = "2";
  refused("SLURM_PROCID=2 is not below the 2 host(s) of min.yaml (a, b)");
  vars["SLURM_PROCID"] = "x1";
  refused("SLURM_PROCID='x1' is not a number");
  vars["SLURM_PROCID"] = "0";
  vars["SLURM_NTASKS"] = "3";
  refused("SLURM_NTASKS=3, but min.yaml has 2 host(s) armada starts (a, b): run srun --ntasks=2");
  vars["SLURM_NTASKS"] = "2";
  vars["SLURMD_NODENAME"] = "b";
  EXPECT_EQ(svc::host_from_env(sc.deploy, "min.yaml", env).name, "b") << "the host named after the node, whatever the rank";
  vars["SLURMD_NODENAME"] = "mine";
  EXPECT_EQ(svc::host_from_env(sc.deploy, "min.yaml", env).name, "a") << "an external host is nobody's node: the rank";
}

}  // namespace
}  // namespace armada
