// The deployment keys of a scenario: hosts, dds, security (see armada/hosts.hpp).
#include "hosts_parse.hpp"

#include <arpa/inet.h>

#include <cctype>
#include <charconv>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

namespace armada {

std::vector<std::string> service_names(int n_followers) {
  std::vector<std::string> v = {"topology", "logger"};
  for (int i = 1; i <= n_followers; ++i) {
    v.push_back("plant-" + std::to_string(i));
    v.push_back("follower-" + std::to_string(i));
  }
  v.push_back("leader");
  return v;
}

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

/// Errors in the parser's format: "FILE:LINE:COL: path: problem (got 'value')".
struct node_ref {
  YAML::Node n;
  std::string path;
  const std::string& file;

  [[noreturn]] void fail(const std::string& problem) const {
    std::ostringstream os;
    os << file;
    const YAML::Mark m = n.Mark();
    os << ':' << (m.line >= 0 ? m.line + 1 : 1) << ':' << (m.column >= 0 ? m.column + 1 : 1);
    os << ": " << path << ": " << problem;
    throw scenario_error(os.str());
  }
  [[noreturn]] void fail_value(const std::string& problem) const {
    std::string text;
    if (n.IsScalar()) text = n.Scalar();
    else {
      YAML::Emitter e;
      e << YAML::Flow << n;
      text = e.c_str();
    }
    fail(problem + " (got '" + text + "')");
  }
  void allow(std::initializer_list<const char*> keys) const {
    if (!n.IsMap()) fail_value("must be a mapping");
    std::set<std::string> seen;
    for (const auto& kv : n) {
      const std::string k = kv.first.Scalar();
      const node_ref key{kv.first, join(k), file};
      if (!seen.insert(k).second) key.fail("duplicate key");
      bool ok = false;
      std::string list;
      for (const char* a : keys) {
        ok = ok || k == a;
        list += std::string(list.empty() ? "" : ", ") + a;
      }
      if (!ok) key.fail("unknown key (allowed here: " + list + ")");
    }
  }
  std::string join(const std::string& key) const { return path.empty() ? key : path + "." + key; }
  bool has(const char* key) const { return n.IsMap() && n[key].IsDefined(); }
  /// A key written with no value is refused, not taken as absent.
  node_ref operator[](const char* key) const {
    if (!has(key)) fail(std::string("missing required key '") + key + "'");
    const node_ref v{n[key], join(key), file};
    if (v.n.IsNull()) v.fail("has no value (remove the key to get its default, if it has one)");
    return v;
  }
  node_ref at(std::size_t i) const {
    if (!n.IsSequence() || i >= n.size()) fail("must be a list");
    return {n[i], path + "[" + std::to_string(i) + "]", file};
  }
  std::string str() const {
    if (!n.IsScalar()) fail_value("must be a string");
    return n.Scalar();
  }
  bool boolean() const {
    if (n.IsScalar() && (n.Scalar() == "true" || n.Scalar() == "false")) return n.Scalar() == "true";
    fail_value("must be true or false");
  }
};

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
  const node_ref top{root, "", file};
  if (top.has("dds")) {
    const node_ref f = top["dds"];
    f.allow({"multicast", "interface", "config", "domain"});
    if (f.has("multicast")) d.dds.multicast = f["multicast"].boolean();
    if (f.has("interface")) {
      d.dds.interface = f["interface"].str();
      if (!valid_name(d.dds.interface)) f["interface"].fail_value("must be a network interface name");
    }
    if (f.has("config")) d.dds.config = resolve(f["config"].str(), file);
    if (f.has("domain")) {
      const std::string s = f["domain"].str();
      int v = -1;
      const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (ec != std::errc() || p != s.data() + s.size() || v < 0 || v > 232)
        f["domain"].fail_value("must be a DDS domain id 0..232");
      d.dds.domain = v;
    }
  }
  if (top.has("security")) {
    const node_ref f = top["security"];
    f.allow({"dir"});
    d.security.dir = resolve(f["dir"].str(), file);
  }
  if (!top.has("hosts")) return d;

  const node_ref hs = top["hosts"];
  if (!hs.n.IsSequence() || hs.n.size() == 0) hs.fail_value("must be a non-empty list of {name, address, services}");
  const std::vector<std::string> all = service_names(n_followers);
  const std::set<std::string> known(all.begin(), all.end());
  std::map<std::string, std::string> placed;  // service -> host
  for (std::size_t i = 0; i < hs.n.size(); ++i) {
    const node_ref h = hs.at(i);
    h.allow({"name", "address", "interface", "services", "processes"});
    host_spec spec;
    spec.name = h["name"].str();
    if (!valid_name(spec.name)) h["name"].fail_value("must be 1-63 letters, digits, '-' or '_'");
    if (d.find(spec.name)) h["name"].fail_value("is already the name of another host");
    spec.address = h["address"].str();
    if (!valid_ipv4(spec.address)) h["address"].fail_value("must be an IPv4 address (a.b.c.d)");
    if (h.has("interface")) {
      spec.interface = h["interface"].str();
      if (!valid_name(spec.interface)) h["interface"].fail_value("must be a network interface name");
    }
    if (h.has("processes")) {
      spec.processes = h["processes"].str();
      if (*spec.processes != "single" && *spec.processes != "per-service")
        h["processes"].fail_value("must be single (every service of the host in one process) or per-service");
    }
    const node_ref sv = h["services"];
    if (!sv.n.IsSequence() || sv.n.size() == 0) sv.fail_value("must be a non-empty list of services");
    for (std::size_t k = 0; k < sv.n.size(); ++k) {
      const node_ref s = sv.at(k);
      const std::string name = s.str();
      if (!known.contains(name))
        s.fail_value("is not a service of this run (leader, topology, logger, plant-1..plant-" + std::to_string(n_followers) +
                     ", follower-1..follower-" + std::to_string(n_followers) + ")");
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
  return d;
}

}  // namespace armada
