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

std::vector<std::string> writer_base::matched_readers_user_data() const {
  std::vector<dds_instance_handle_t> handles(16);
  while (true) {
    const dds_return_t n = check(dds_get_matched_subscriptions(get(), handles.data(), handles.size()), "dds_get_matched_subscriptions");
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));  // more matched than room: ask again
  }
  std::vector<std::string> out;
  out.reserve(handles.size());
  for (const dds_instance_handle_t h : handles) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(get(), h);
    if (ep == nullptr) continue;  // unmatched since the list was taken
    void* data = nullptr;
    size_t size = 0;
    std::string ud;
    if (ep->qos && dds_qget_userdata(ep->qos, &data, &size) && data) ud.assign(static_cast<const char*>(data), size);
    dds_free(data);
    dds_builtintopic_free_endpoint(ep);
    out.push_back(std::move(ud));
  }
  return out;
}

bool writer_base::wait_for_matched(std::size_t n, std::chrono::nanoseconds timeout) const {
  return detail::poll_until([&] { return matched_count() >= n; }, timeout);
}

}  // namespace armada::dds
