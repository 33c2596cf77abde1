#include "isolation.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace armada::dds {
namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// The loopback configuration plus a config-level trace into a file of our own, so
// a test can see which settings Cyclone actually applied.
struct traced_config {
  std::string path = "/tmp/armada_dds_trace_" + std::to_string(::getpid()) + ".log";
  std::string xml;
  explicit traced_config(const loopback_options& o = {}) : xml(loopback_config_xml(o)) {
    xml.insert(xml.find("</Domain>"),
               "<Tracing><Verbosity>config</Verbosity><OutputFile>" + path + "</OutputFile></Tracing>");
  }
  ~traced_config() { std::remove(path.c_str()); }
  std::string trace() const {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
};

void expect_loopback_applied(const std::string& trace) {
  EXPECT_TRUE(contains(trace, "General/Interfaces/NetworkInterface[@address]: 127.0.0.1 {0}"));
  EXPECT_TRUE(contains(trace, "General/AllowMulticast/#text: false {0}"));
  EXPECT_TRUE(contains(trace, "Discovery/ParticipantIndex/#text: auto {0}"));
  EXPECT_TRUE(contains(trace, "Discovery/Peers/Peer[@Address]: 127.0.0.1 {0}"));
}

TEST(config_test, loopback_xml_has_the_isolation_settings) {
  const std::string xml = loopback_config_xml();
  EXPECT_TRUE(contains(xml, "<NetworkInterface address=\"127.0.0.1\"/>")) << xml;
  EXPECT_TRUE(contains(xml, "<AllowMulticast>false</AllowMulticast>")) << xml;
  EXPECT_TRUE(contains(xml, "<ParticipantIndex>auto</ParticipantIndex>")) << xml;
  EXPECT_TRUE(contains(xml, "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>")) << xml;
  EXPECT_TRUE(contains(xml, "<Peer address=\"127.0.0.1\"/>")) << xml;
  EXPECT_FALSE(contains(xml, "LeaseDuration")) << xml;
}

TEST(config_test, loopback_xml_options) {
  loopback_options o;
  o.max_auto_participant_index = 60;
  o.lease_duration = std::chrono::milliseconds(1500);
  const std::string xml = loopback_config_xml(o);
  EXPECT_TRUE(contains(xml, "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>")) << xml;
  EXPECT_TRUE(contains(xml, "<LeaseDuration>1500ms</LeaseDuration>")) << xml;
}

TEST(config_test, domain_is_registered_while_alive_and_unique) {
  const dds_domainid_t id = test::test_domain_id();
  EXPECT_FALSE(domain::configured(id));
  {
    domain d(id, loopback_config_xml());
    EXPECT_EQ(d.id(), id);
    EXPECT_TRUE(domain::configured(id));
    try {
      domain again(id, loopback_config_xml());
      FAIL() << "a second domain with the same id was created";
    } catch (const error& e) {
      EXPECT_EQ(e.retcode(), DDS_RETCODE_PRECONDITION_NOT_MET);
    }
    domain moved(std::move(d));
    EXPECT_TRUE(domain::configured(id));
    EXPECT_EQ(moved.id(), id);
  }
  EXPECT_FALSE(domain::configured(id));
}

TEST(config_test, a_domain_object_applies_its_configuration) {
  loopback_options o;
  o.max_auto_participant_index = 45;
  o.lease_duration = std::chrono::milliseconds(1500);
  const traced_config cfg(o);
  {
    domain d(test::test_domain_id(), cfg.xml);
    participant p(d);
  }
  const std::string trace = cfg.trace();
  expect_loopback_applied(trace);
  EXPECT_TRUE(contains(trace, "Discovery/MaxAutoParticipantIndex/#text: 45 {0}"));
  EXPECT_TRUE(contains(trace, "Discovery/LeaseDuration/#text: 1500 ms {0}"));
}

TEST(config_test, set_config_env_configures_participants_without_a_domain_object) {
  const char* saved = std::getenv("CYCLONEDDS_URI");
  const std::string restore = saved != nullptr ? saved : "";
  const traced_config cfg;
  set_config_env(cfg.xml);
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), cfg.xml);
  const dds_domainid_t id = test::test_domain_id();
  ASSERT_FALSE(domain::configured(id));
  {
    participant p(id);
    EXPECT_EQ(p.domain_id(), id);
  }
  if (saved != nullptr)
    set_config_env(restore);
  else
    ::unsetenv("CYCLONEDDS_URI");
  expect_loopback_applied(cfg.trace());
}

TEST(config_test, a_bad_configuration_is_refused) {
  EXPECT_THROW(domain(test::test_domain_id(), "<CycloneDDS><Domain><General><NoSuchElement/>"
                                              "</General></Domain></CycloneDDS>"),
               error);
  EXPECT_THROW(domain(233, loopback_config_xml()), error);  // ports out of range
}

TEST(config_test, participants_on_a_loopback_domain_discover_each_other) {
  domain d(test::test_domain_id(), loopback_config_xml());
  participant a(d);
  participant b(d);
  const std::string part = test::unique_partition();
  topic<armada_ServiceEvent> ta(a);
  topic<armada_ServiceEvent> tb(b);
  publisher pub(a, part);
  subscriber sub(b, part);
  writer<armada_ServiceEvent> wr(pub, ta);
  reader<armada_ServiceEvent> rd(sub, tb);
  EXPECT_TRUE(wr.wait_for_matched(1, std::chrono::seconds(5)));
  EXPECT_TRUE(rd.wait_for_matched(1, std::chrono::seconds(5)));
}

}  // namespace
}  // namespace armada::dds
