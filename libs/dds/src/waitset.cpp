#include "armada/dds/waitset.hpp"

#include "armada/dds/error.hpp"

namespace armada::dds {

read_condition::read_condition(const reader_base& rd, std::uint32_t mask)
    : entity(dds_create_readcondition(rd.get(), mask), "dds_create_readcondition") {}

waitset::waitset(const participant& pp) : entity(dds_create_waitset(pp.get()), "dds_create_waitset") {}

void waitset::attach(const entity& e, dds_attach_t cookie) {
  check(dds_waitset_attach(get(), e.get(), cookie), "dds_waitset_attach");
}

void waitset::detach(const entity& e) { check(dds_waitset_detach(get(), e.get()), "dds_waitset_detach"); }

std::size_t waitset::wait(std::chrono::nanoseconds timeout, std::span<dds_attach_t> triggered) {
  return static_cast<std::size_t>(check(
      dds_waitset_wait(get(), triggered.data(), triggered.size(), to_dds_duration(timeout)),
      "dds_waitset_wait"));
}

}  // namespace armada::dds
