// The deployment keys of a scenario: hosts, dds, security (see armada/hosts.hpp).
#include "hosts_parse.hpp"
#include "yaml_field.hpp"

#include <arpa/inet.h>

#include <cctype>
#include <charconv>
#include <filesystem>
#include <algorithm>
#include <map>
#include <set>

namespace armada {

using scenario_parse::field;

const host_spec* deployment::find(const std::string& name) const {
  for (const host_spec& h : hosts)
    if (h.name == name) return &h;
  return nullptr;
}

const host_spec* deployment::host_of(const std::string& service) const {
  for (const host_spec& h : hosts)
    for (const std::string& s : h.services)
      if (s == service) return &h;
  return nullptr;
}

namespace {

bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 63) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) return false;
  return true;
}

bool valid_ipv4(const std::string& s) {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

/// A path relative to the scenario file's folder.
std::string resolve(const std::string& p, const std::string& scenario_file) {
  const std::filesystem::path path(p);
  if (path.is_absolute()) return path.lexically_normal().string();
  return std::filesystem::absolute(std::filesystem::path(scenario_file).parent_path() / path).lexically_normal().string();
}

}  // namespace

deployment parse_deployment(const YAML::Node& root, const std::string& file, int n_followers) {
  deployment d;
  const field top(root, "", &file);
  if (top.has("dds")) {
    const field f = top["dds"];
    f.allow_keys({"multicast", "interface", "config", "domain", "representation"});
    if (f.has("multicast")) d.dds.multicast = f["multicast"].as_bool();
    if (f.has("interface")) {
      d.dds.interface = f["interface"].as_string();
      if (!valid_name(d.dds.interface)) f["interface"].fail_value("must be a network interface name");
    }
    if (f.has("config")) d.dds.config = resolve(f["config"].as_string(), file);
    if (f.has("domain")) {
      const std::string s = f["domain"].as_string();
      int v = -1;
      const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (ec != std::errc() || p != s.data() + s.size() || v < 0 || v > 232)
        f["domain"].fail_value("must be a DDS domain id 0..232");
      d.dds.domain = v;
    }
    if (f.has("representation"))  // the order of dds_representation
      d.dds.representation = static_cast<dds_representation>(f["representation"].as_choice({"xcdr2", "xcdr1"}));
  }
  if (top.has("security")) {
    const field f = top["security"];
    f.allow_keys({"dir"});
    d.security.dir = resolve(f["dir"].as_string(), file);
  }
  if (!top.has("hosts")) return d;

  const field hs = top["hosts"];
  if (!hs.is_seq() || hs.size() == 0) hs.fail_value("must be a non-empty list of {name, address, services}");
  const std::vector<std::string> all = service_names(n_followers);
  const std::set<std::string> known(all.begin(), all.end());
  std::map<std::string, std::string> placed;  // service -> host
  for (std::size_t i = 0; i < hs.size(); ++i) {
    const field h = hs.at(i);
    h.allow_keys({"name", "address", "interface", "services", "processes", "external"});
    host_spec spec;
    spec.name = h["name"].as_string();
    if (!valid_name(spec.name)) h["name"].fail_value("must be 1-63 letters, digits, '-' or '_'");
    if (d.find(spec.name)) h["name"].fail_value("is already the name of another host");
    spec.address = h["address"].as_string();
    if (!valid_ipv4(spec.address)) h["address"].fail_value("must be an IPv4 address (a.b.c.d)");
    if (h.has("interface")) {
      spec.interface = h["interface"].as_string();
      if (!valid_name(spec.interface)) h["interface"].fail_value("must be a network interface name");
    }
    if (h.has("processes")) {
      spec.processes = h["processes"].as_string();
      if (*spec.processes != "single" && *spec.processes != "per-service")
        h["processes"].fail_value("must be single (every service of the host in one process) or per-service");
    }
    if (auto e = h.optional("external")) spec.external = e->as_bool();
    const field sv = h["services"];
    if (!sv.is_seq() || sv.size() == 0) sv.fail_value("must be a non-empty list of services");
    for (std::size_t k = 0; k < sv.size(); ++k) {
      const field s = sv.at(k);
      const std::string name = s.as_string();
      if (!known.contains(name))
        s.fail_value("is not a service of this run (" + service_list_text(n_followers) + ")");
      if (auto it = placed.find(name); it != placed.end())
        s.fail_value("already runs on host '" + it->second + "' (every service runs on exactly one host)");
      placed[name] = spec.name;
      spec.services.push_back(name);
    }
    d.hosts.push_back(std::move(spec));
  }
  std::string missing;
  for (const std::string& s : all)
    if (!placed.contains(s)) missing += (missing.empty() ? "" : ", ") + s;
  if (!missing.empty()) hs.fail("every service must run on one host; on none: " + missing);
  if (std::all_of(d.hosts.begin(), d.hosts.end(), [](const host_spec& h) { return h.external; }))
    hs.fail("every host is external: armada would start nothing (external: true marks a host whose services are your own programs)");
  return d;
}

}  // namespace armada
