#include "isolation.hpp"

#include <unistd.h>

#include <cstdint>
#include <string_view>

namespace armada::dds::test {
namespace {

std::string full_test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return info == nullptr ? std::string("no_test") : std::string(info->test_suite_name()) + "." + info->name();
}

// FNV-1a: stable across runs and platforms, unlike std::hash.
std::uint32_t fnv1a(std::string_view s) {
  std::uint32_t h = 2166136261u;
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 16777619u;
  }
  return h;
}

}  // namespace

dds_domainid_t test_domain_id() { return 100 + fnv1a(full_test_name()) % 100; }

std::string unique_partition() { return full_test_name() + "." + std::to_string(::getpid()); }

dds_test::dds_test()
    : domain_(test_domain_id(), loopback_config_xml()),
      participant_(domain_),
      partition_(unique_partition()) {}

}  // namespace armada::dds::test
