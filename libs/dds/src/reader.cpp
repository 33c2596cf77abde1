#include "armada/dds/reader.hpp"

#include "detail.hpp"

#include <dds/ddsi/ddsi_serdata.h>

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

std::size_t reader_base::fill_serialized(void** samples, dds_sample_info_t* infos, std::vector<std::byte>* cdr,
                                         std::size_t n, std::uint32_t mask) {
  if (serdata_.size() < n)
    serdata_.resize(n);
  const auto got = static_cast<std::size_t>(
      check(dds_takecdr(get(), serdata_.data(), static_cast<std::uint32_t>(n), infos, mask), "dds_takecdr"));
  std::size_t i = 0;
  try {
    for (; i < got; ++i) {
      ddsi_serdata* sd = serdata_[i];
      if (infos[i].valid_data) {
        const std::uint32_t size = ddsi_serdata_size(sd);
        cdr[i].resize(size);
        ddsi_serdata_to_ser(sd, 0, size, cdr[i].data());
        if (!ddsi_serdata_to_sample(sd, samples[i], nullptr, nullptr)) {
          infos[i].valid_data = false;  // malformed: never handed out as data
          cdr[i].clear();
        }
      } else {
        cdr[i].clear();
      }
      ddsi_serdata_unref(sd);
    }
  } catch (...) {
    for (; i < got; ++i)  // (only std::bad_alloc can get here) release what was taken
      ddsi_serdata_unref(serdata_[i]);
    throw;
  }
  return got;
}

}  // namespace armada::dds
