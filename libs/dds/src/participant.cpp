#include "armada/dds/participant.hpp"

#include "armada/dds/error.hpp"

#include <cstdlib>
#include <string>

namespace armada::dds {
namespace {

dds_entity_t create_participant(dds_domainid_t id, const dds_qos_t* q) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (!domain::configured(id) && (uri == nullptr || *uri == '\0'))
    throw_error(DDS_RETCODE_PRECONDITION_NOT_MET,
                "participant: domain " + std::to_string(id) +
                    " has no configuration (create armada::dds::domain first or set CYCLONEDDS_URI)");
  const dds_entity_t pp = dds_create_participant(id, q, nullptr);
  if (pp < 0)
    throw_error(pp, "dds_create_participant on domain " + std::to_string(id) +
                        " failed (Cyclone's log says why; with <ParticipantIndex>auto, a host whose indices up to "
                        "MaxAutoParticipantIndex are all taken fails so, e.g. when another run uses the same domain on this "
                        "host: give one of them another domain, --domain or dds.domain)");
  return pp;
}

}  // namespace

participant::participant(dds_domainid_t id)
    : entity(create_participant(id, nullptr), "dds_create_participant"), representation_(domain::representation_of(id)) {}

participant::participant(dds_domainid_t id, const qos& q)
    : entity(create_participant(id, q.get()), "dds_create_participant"), representation_(domain::representation_of(id)) {}

participant::participant(dds_domainid_t id, data_representation r)
    : entity(create_participant(id, nullptr), "dds_create_participant"), representation_(r) {}

dds_domainid_t participant::domain_id() const {
  dds_domainid_t id = 0;
  check(dds_get_domainid(get(), &id), "dds_get_domainid");
  return id;
}

// The partition "" is the default partition.
publisher::publisher(const participant& pp, const std::string& partition)
    : publisher(pp, qos{}.partition(partition)) {}

publisher::publisher(const participant& pp, const qos& q)
    : entity(dds_create_publisher(pp.get(), q.get(), nullptr), "dds_create_publisher") {}

// The partition "" is the default partition.
subscriber::subscriber(const participant& pp, const std::string& partition)
    : subscriber(pp, qos{}.partition(partition)) {}

subscriber::subscriber(const participant& pp, const qos& q)
    : entity(dds_create_subscriber(pp.get(), q.get(), nullptr), "dds_create_subscriber") {}

}  // namespace armada::dds
