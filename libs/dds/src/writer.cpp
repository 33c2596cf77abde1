#include "armada/dds/writer.hpp"

#include "detail.hpp"

namespace armada::dds {

writer_base::writer_base(const publisher& pub, const entity& tp, const dds_qos_t* q)
    : entity(dds_create_writer(pub.get(), tp.get(), q, nullptr), "dds_create_writer") {}

void writer_base::flush() { dds_write_flush(get()); }

void writer_base::assert_liveliness() {
  check(dds_assert_liveliness(get()), "dds_assert_liveliness");
}

std::size_t writer_base::matched_count() const {
  return static_cast<std::size_t>(
      check(dds_get_matched_subscriptions(get(), nullptr, 0), "dds_get_matched_subscriptions"));
}

bool writer_base::wait_for_matched(std::size_t n, std::chrono::nanoseconds timeout) const {
  return detail::poll_until([&] { return matched_count() >= n; }, timeout);
}

}  // namespace armada::dds
