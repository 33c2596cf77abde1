#include "armada/dds/config.hpp"

#include "armada/dds/error.hpp"

#include <cerrno>
#include <mutex>
#include <map>
#include <utility>

namespace armada::dds {
namespace {

// Domain ids with a live `domain` object, and its data representation; read by
// `participant` to refuse creating a participant that would run on Cyclone's default
// configuration, and to take the domain's representation.
struct domain_registry {
  std::mutex mutex;
  std::map<dds_domainid_t, data_representation> ids;
};

domain_registry& registry() {
  static domain_registry r;
  return r;
}

}  // namespace

std::string loopback_config_xml(const loopback_options& options) {
  std::string xml =
      "<CycloneDDS><Domain id=\"any\">"
      "<General>"
      "<Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast>"
      "</General>"
      "<Discovery>"
      "<ParticipantIndex>auto</ParticipantIndex>"
      "<MaxAutoParticipantIndex>";
  xml += std::to_string(options.max_auto_participant_index);
  xml += "</MaxAutoParticipantIndex>"
         "<Peers><Peer address=\"127.0.0.1\"/></Peers>";
  if (options.lease_duration) {
    xml += "<LeaseDuration>";
    xml += std::to_string(options.lease_duration->count());
    xml += "ms</LeaseDuration>";
  }
  xml += "</Discovery>";
  xml += "<Internal>";
  if (options.write_batch) xml += "<WriteBatch>true</WriteBatch>";
  // A reliable writer blocks once its unacknowledged data pass the high watermark. Over
  // loopback a fixed, generous one: a reader that lags (a restarted logger catching up)
  // must not make a writer block inside a listener that its peers wait on.
  xml += "<Watermarks><WhcAdaptive>false</WhcAdaptive><WhcHigh>";
  xml += std::to_string(options.whc_high_bytes);
  xml += "B</WhcHigh><WhcHighInit>";
  xml += std::to_string(options.whc_high_bytes);
  xml += "B</WhcHighInit></Watermarks></Internal>";
  xml += "</Domain></CycloneDDS>";
  return xml;
}

const char* to_string(data_representation r) noexcept { return r == data_representation::xcdr1 ? "xcdr1" : "xcdr2"; }

void set_config_env(const std::string& config) {
  if (::setenv("CYCLONEDDS_URI", config.c_str(), 1) != 0)
    throw_error(errno == ENOMEM ? DDS_RETCODE_OUT_OF_RESOURCES : DDS_RETCODE_BAD_PARAMETER,
                "setenv CYCLONEDDS_URI");
}

domain::domain(dds_domainid_t id, const std::string& config, data_representation representation)
    : entity(dds_create_domain(id, config.c_str()), "dds_create_domain"), id_(id), representation_(representation) {
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  r.ids[id_] = representation_;
}

domain::domain(domain&& other) noexcept
    : entity(std::move(other)),
      id_(std::exchange(other.id_, DDS_DOMAIN_DEFAULT)),
      representation_(other.representation_) {}

domain& domain::operator=(domain&& other) noexcept {
  if (this != &other) {
    unregister();
    entity::operator=(std::move(other));
    id_ = std::exchange(other.id_, DDS_DOMAIN_DEFAULT);
    representation_ = other.representation_;
  }
  return *this;
}

domain::~domain() { unregister(); }

void domain::unregister() noexcept {
  if (!*this)
    return;
  reset();
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  r.ids.erase(id_);
}

bool domain::configured(dds_domainid_t id) noexcept {
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  return r.ids.contains(id);
}

data_representation domain::representation_of(dds_domainid_t id) noexcept {
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  const auto it = r.ids.find(id);
  return it == r.ids.end() ? data_representation::xcdr2 : it->second;
}

}  // namespace armada::dds
