#include "armada/dds/reader.hpp"

#include "detail.hpp"

#include <algorithm>

namespace armada::dds {

reader_base::reader_base(const subscriber& sub, const entity& tp, const dds_qos_t* q)
    : entity(dds_create_reader(sub.get(), tp.get(), q, nullptr), "dds_create_reader"),
      waitset_(dds_create_waitset(check(dds_get_participant(get()), "dds_get_participant")),
               "dds_create_waitset"),
      not_read_(dds_create_readcondition(get(), not_read_state), "dds_create_readcondition") {
  check(dds_waitset_attach(waitset_.get(), not_read_.get(), 0), "dds_waitset_attach");
}

std::size_t reader_base::matched_count() const {
  return static_cast<std::size_t>(
      check(dds_get_matched_publications(get(), nullptr, 0), "dds_get_matched_publications"));
}

bool reader_base::wait_for_matched(std::size_t n, std::chrono::nanoseconds timeout) const {
  return detail::poll_until([&] { return matched_count() >= n; }, timeout);
}

bool reader_base::wait_for_data(std::chrono::nanoseconds timeout) {
  return check(dds_waitset_wait(waitset_.get(), nullptr, 0, to_dds_duration(timeout)),
               "dds_waitset_wait") > 0;
}

std::size_t reader_base::fill(void** samples, dds_sample_info_t* infos, std::size_t n,
                              std::uint32_t mask, bool take) {
  const auto max = static_cast<std::uint32_t>(n);
  const dds_return_t rc = take ? dds_take_mask(get(), samples, infos, n, max, mask)
                               : dds_read_mask(get(), samples, infos, n, max, mask);
  return static_cast<std::size_t>(check(rc, take ? "dds_take_mask" : "dds_read_mask"));
}

}  // namespace armada::dds
