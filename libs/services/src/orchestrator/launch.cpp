// `armada launch`: one host's share of a run described by the scenario's hosts section.
#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <ostream>

#include "armada/error.hpp"
#include "armada/exit_status.hpp"
#include "armada/service_kind.hpp"
#include "armada/services/cyclone_config.hpp"
#include "armada/services/orchestrator.hpp"

namespace armada::svc {

std::uint64_t derived_run_id(const std::string& scenario_text, const run_command_options& o) {
  std::string key = scenario_text;
  key += "\n--mode=" + std::string(o.mode ? to_string(*o.mode) : "");
  key += "\n--rtf=" + (o.rtf ? std::to_string(*o.rtf) : std::string());
  key += "\n--duration=" + (o.duration ? std::to_string(*o.duration) : std::string());
  key += "\n--seed=" + (o.seed ? std::to_string(*o.seed) : std::string());
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bit
  for (unsigned char c : key) {
    h ^= c;
    h *= 1099511628211ull;
  }
  h >>= 2;  // fits an int64 on every command line
  return h == 0 ? 1 : h;
}

const host_spec& host_from_env(const deployment& d, const std::string& scenario_path,
                               const std::function<std::optional<std::string>(const char*)>& env) {
  std::vector<const host_spec*> started;
  for (const host_spec& h : d.hosts)
    if (!h.external) started.push_back(&h);
  std::string names;
  for (const host_spec* h : started) names += (names.empty() ? "" : ", ") + h->name;
  auto number = [&](const char* var) {
    const std::optional<std::string> v = env(var);
    if (!v) throw input_error(std::string("--host-from-env: ") + var + " is not set: run it as a Slurm task (srun --ntasks=" +
                              std::to_string(started.size()) + " armada launch ... --host-from-env), or give --host NAME");
    std::size_t n = 0;
    const auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
    if (v->empty() || ec != std::errc() || end != v->data() + v->size())
      throw input_error(std::string("--host-from-env: ") + var + "='" + *v + "' is not a number");
    return n;
  };
  const std::size_t tasks = number("SLURM_NTASKS");
  if (tasks != started.size())
    throw input_error("--host-from-env: SLURM_NTASKS=" + std::to_string(tasks) + ", but " + scenario_path + " has " +
                      std::to_string(started.size()) + " host(s) armada starts (" + names + "): run srun --ntasks=" +
                      std::to_string(started.size()));
  // A host named after this task's node (one task per node) is this task's; else its rank.
  if (const auto node = env("SLURMD_NODENAME"))
    for (const host_spec* h : started)
      if (h->name == *node) return *h;
  const std::size_t task = number("SLURM_PROCID");
  if (task >= started.size())
    throw input_error("--host-from-env: SLURM_PROCID=" + std::to_string(task) + " is not below the " + std::to_string(started.size()) +
                      " host(s) of " + scenario_path + " (" + names + ")");
  return *started[task];
}

int launch_command(const launch_command_options& lo, std::ostream& out) {
  run_command_options o = lo.run;
  service_options so = service_options_of(o);
  const scenario sc = load_for_service(so);
  check_live(o, sc);
  const deployment& d = sc.deploy;
  if (d.hosts.empty())
    throw input_error(o.scenario_path + ": no hosts section: 'armada launch' needs one (or use 'armada run' on one machine)");
  auto getenv = [](const char* var) -> std::optional<std::string> {
    const char* v = std::getenv(var);
    return v ? std::optional<std::string>(v) : std::nullopt;
  };
  const host_spec* self = lo.host_from_env ? &host_from_env(d, o.scenario_path, getenv) : d.find(lo.host);
  if (!self) {
    std::string names;
    for (const host_spec& h : d.hosts) names += (names.empty() ? "" : ", ") + h.name;
    throw input_error("--host " + lo.host + ": not a host of " + o.scenario_path + " (hosts: " + names + ")");
  }
  so.run_id = lo.run_id ? *lo.run_id : derived_run_id(sc.text, o);
  if (so.run_id == 0) throw input_error("--run-id must be > 0");
  so.domain = lo.domain ? *lo.domain : d.dds.domain ? *d.dds.domain : static_cast<int>(1 + so.run_id % 99);
  so.partition = partition_of(so);

  // Slurm tasks may share one folder: the logger's host writes the run's outputs there, each
  // other host its logs and configuration into hosts/<name>.
  const auto& mine = self->services;
  if (lo.host_from_env && std::find(mine.begin(), mine.end(), service_name(service_kind::logger)) == mine.end())
    o.out_dir = (std::filesystem::path(o.out_dir) / "hosts" / self->name).string();
  prepare_out_dir(o.out_dir, o.force);
  const std::string user = !o.dds_config.empty() ? o.dds_config : d.dds.config;
  if (!user.empty()) {
    so.dds_config = user.find('<') == std::string::npos && !user.starts_with("file:") ? "file://" + user : user;
  } else {
    host_config_options ho;
    ho.lease = o.lease;
    const std::string secure = !o.secure_dir.empty() ? o.secure_dir : d.security.dir;
    if (!secure.empty()) ho.security_dir = std::filesystem::absolute(secure).string();
    so.dds_config = write_config(host_config_xml(d, *self, ho), o.out_dir);
  }
  if (self->external) {  // nothing to start: say what the user's own services need
    out << "host " << self->name << " is external: armada starts nothing here. Its services (";
    for (std::size_t i = 0; i < self->services.size(); ++i) out << (i ? "," : "") << self->services[i];
    out << ") are your own programs (docs/protocol.md); give them run id " << so.run_id << ", domain " << so.domain << ", partition "
        << so.partition << ", protocol " << protocol_version() << ", CYCLONEDDS_URI=" << so.dds_config << "\n";
    for (const std::string& f : write_external_setups(sc, so, self->services, o.out_dir)) out << "  setup: " << f << "\n";
    return code(exit_status::ok);
  }
  out << "host " << self->name << " (" << self->address << "): run id " << so.run_id << ", domain " << so.domain
      << ", partition " << so.partition << ", DDS configuration " << so.dds_config << "\n"
      << std::flush;

  service_plan plan;
  plan.so = so;
  plan.services = self->services;
  plan.host = self->name;
  for (const host_spec& h : d.hosts)
    if (h.external) plan.external.insert(plan.external.end(), h.services.begin(), h.services.end());
  so.external = plan.external;
  plan.so = so;
  plan.layout = layout_for(o, sc, o.processes.value_or(self->processes ? parse_process_layout(*self->processes, "hosts: processes")
                                                                           : process_layout::single),
                           out);
  return run_services(o, sc, plan, out);
}

}  // namespace armada::svc
