#include "armada/services/cyclone_config.hpp"

#include <algorithm>
#include <set>

#include "armada/error.hpp"

namespace armada::svc {

int max_participant_index(const deployment& d) {
  std::size_t most = 0;
  for (const host_spec& h : d.hosts) most = std::max(most, h.services.size());
  // + the launcher; + 8 for tools and a restarted service whose old index is not yet free.
  return std::max(9, static_cast<int>(most) + 1 + 8);
}

std::string host_config_xml(const deployment& d, const host_spec& self, const host_config_options& o) {
  const std::string iface = !self.interface.empty() ? self.interface : d.dds.interface;
  std::string xml = "<CycloneDDS><Domain id=\"any\"><General><Interfaces>";
  xml += iface.empty() ? "<NetworkInterface address=\"" + self.address + "\"/>" : "<NetworkInterface name=\"" + iface + "\"/>";
  xml += "</Interfaces><AllowMulticast>";
  xml += d.dds.multicast ? "true" : "false";
  xml += "</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>";
  xml += std::to_string(max_participant_index(d));
  xml += "</MaxAutoParticipantIndex><Peers>";
  std::set<std::string> seen;
  for (const host_spec& h : d.hosts)
    if (seen.insert(h.address).second) xml += "<Peer address=\"" + h.address + "\"/>";
  xml += "</Peers><LeaseDuration>" + std::to_string(static_cast<long long>(o.lease * 1000)) + "ms</LeaseDuration></Discovery>";
  // A lost packet on a real link: repair it in milliseconds, not Cyclone's ~100 ms, and never
  // block a writer on its unacknowledged history. Lockstep services write from Cyclone's
  // receive thread; a write blocked on acknowledgements that the same thread would process
  // stalls until its max_blocking_time (measured: dds_write timeouts at 5% loss with the
  // adaptive 30 kB watermark). Lockstep keeps the history small anyway (a few steps).
  xml += "<Internal><HeartbeatInterval>5ms</HeartbeatInterval><NackDelay>1ms</NackDelay><AckDelay>1ms</AckDelay>"
         "<Watermarks><WhcAdaptive>false</WhcAdaptive><WhcHighInit>4MB</WhcHighInit><WhcHigh>4MB</WhcHigh></Watermarks></Internal>";
  if (!o.security_dir.empty()) xml += security_xml(o.security_dir);
  xml += "</Domain></CycloneDDS>";
  return xml;
}

std::string security_xml(const std::string& dir) {
  const std::string f = "file:" + dir + "/";
  return "<Security><Authentication>"
         "<Library path=\"dds_security_auth\" initFunction=\"init_authentication\" finalizeFunction=\"finalize_authentication\"/>"
         "<IdentityCA>" + f + "identity_ca.pem</IdentityCA>"
         "<IdentityCertificate>" + f + "${ARMADA_SERVICE}/cert.pem</IdentityCertificate>"
         "<PrivateKey>" + f + "${ARMADA_SERVICE}/key.pem</PrivateKey>"
         "</Authentication><AccessControl>"
         "<Library path=\"dds_security_ac\" initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\"/>"
         "<PermissionsCA>" + f + "permissions_ca.pem</PermissionsCA>"
         "<Governance>" + f + "governance.p7s</Governance>"
         "<Permissions>" + f + "${ARMADA_SERVICE}/permissions.p7s</Permissions>"
         "</AccessControl><Cryptographic>"
         "<Library path=\"dds_security_crypto\" initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\"/>"
         "</Cryptographic></Security>";
}

std::string with_security(const std::string& xml, const std::string& dir) {
  const auto at = xml.find("</Domain>");
  if (at == std::string::npos) throw input_error("the DDS configuration has no <Domain> element to add <Security> to");
  std::string out = xml;
  out.insert(at, security_xml(dir));
  return out;
}

}  // namespace armada::svc
