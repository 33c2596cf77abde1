#include "service_sets.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <set>
#include <thread>

#include <spdlog/fmt/fmt.h>

#include "armada/services/host.hpp"

namespace armada::svc {

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using clock_type = std::chrono::steady_clock;

/// fork + exec with stdout/stderr into `log`; the child dies with its parent. Everything the
/// child needs (argv, envp, the log path, the error text) is built before `fork`: the parent has
/// threads (DDS, Asio), and between fork and exec the child may only make async-signal-safe
/// calls (no malloc, no setenv, no stdio), or it could deadlock on a lock another thread held.
pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const fs::path& log, const std::string& service) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // The environment, with ARMADA_SERVICE=<name> (it picks the DDS Security identity, see
  // cyclone_config.hpp) replacing any inherited value.
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "ARMADA_SERVICE=", 15) != 0) env_strings.emplace_back(*e);
  env_strings.push_back("ARMADA_SERVICE=" + service);
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  const std::string log_path = log.string();
  const std::string exec_failed = "exec " + exe + " failed\n";
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the parent died before prctl
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigaction(SIGINT, &dfl, nullptr);
    sigaction(SIGTERM, &dfl, nullptr);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execve(exe.c_str(), argv.data(), envp.data());
    [[maybe_unused]] const ssize_t w = write(2, exec_failed.data(), exec_failed.size());
    _exit(127);
  }
  return pid;
}

class process_set final : public service_set {
public:
  explicit process_set(const set_options& o) : dir_(o.out_dir) {
    const service_options& so = o.so;
    const std::vector<std::string> common = service_arguments(so, o.scenario_mode);
    for (const std::string& name : o.services) {
      child c;
      c.name = name;
      const service_id id = *parse_service_id(name);
      c.exe = o.bin_dir + "/armada-" + std::string(id.info().name);
      c.args = common;
      if (id.info().ends_run) {
        c.args.insert(c.args.end(), {"--out", o.out_dir.string()});
        if (!so.record) c.args.push_back("--no-mcap");
        if (!so.live.empty()) c.args.insert(c.args.end(), {"--live", so.live, "--live-rate", fmt::format("{}", so.live_rate)});
        for (const std::string& e : so.external) c.args.insert(c.args.end(), {"--external", e});
      } else if (id.info().indexed) {
        c.args.insert(c.args.end(), {"--id", std::to_string(id.index)});
      }
      c.pid = spawn(c.exe, c.args, log_of(name), name);
      kids_.push_back(std::move(c));
    }
  }
  ~process_set() override { stop_all(5000ms); }

  std::optional<int> status(const std::string& name) override {
    reap();
    return find(name).status;
  }
  std::optional<double> ended_at(const std::string& name) override {
    reap();
    return find(name).ended;
  }
  void kill(const std::string& name) override {
    child& c = find(name);
    if (c.status) return;
    ::kill(c.pid, SIGKILL);
    int st = 0;
    waitpid(c.pid, &st, 0);
    c.status = signalled(SIGKILL);
  }
  void restart(const std::string& name, std::optional<double> start_epoch) override {
    child& c = find(name);
    std::vector<std::string> args = c.args;
    args.push_back("--restart");
    if (start_epoch) args.insert(args.end(), {"--start-epoch", fmt::format("{:.6f}", *start_epoch)});
    ++c.restarts;
    c.pid = spawn(c.exe, args, dir_ / "logs" / (c.name + ".restart-" + std::to_string(c.restarts) + ".log"), c.name);
    c.status.reset();
    c.ended.reset();
  }
  /// SIGTERM to every running child, then SIGKILL to those still running after `grace`.
  void stop_all(std::chrono::milliseconds grace) override {
    for (auto& c : kids_)
      if (!c.status) ::kill(c.pid, SIGTERM);
    const auto until = clock_type::now() + grace;
    while (clock_type::now() < until) {
      reap();
      if (std::all_of(kids_.begin(), kids_.end(), [](const child& c) { return c.status.has_value(); })) return;
      std::this_thread::sleep_for(20ms);
    }
    for (auto& c : kids_)
      if (!c.status) {
        ::kill(c.pid, SIGKILL);
        int st = 0;
        waitpid(c.pid, &st, 0);
        c.status = signalled(SIGKILL);
      }
  }
  fs::path log_of(const std::string& name) const override { return dir_ / "logs" / (name + ".log"); }

private:
  struct child {
    std::string name, exe;
    std::vector<std::string> args;
    pid_t pid = -1;
    std::optional<int> status;  // exit code, or 128 + signal
    std::optional<double> ended;  // when its exit was seen [s since the epoch]
    int restarts = 0;
  };
  void reap() {
    for (auto& c : kids_) {
      if (c.status || c.pid <= 0) continue;
      int st = 0;
      if (waitpid(c.pid, &st, WNOHANG) == c.pid) {
        c.status = WIFEXITED(st) ? WEXITSTATUS(st) : signalled(WTERMSIG(st));
        c.ended = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
      }
    }
  }
  child& find(const std::string& name) {
    for (auto& c : kids_)
      if (c.name == name) return c;
    throw std::logic_error("no service " + name);
  }
  fs::path dir_;
  std::vector<child> kids_;
};

class in_process_set final : public service_set {
public:
  in_process_set(const set_options& o, run_env& env) : dir_(o.out_dir), names_(o.services) {
    host_options h;
    h.services = o.services;
    h.log_dir = (dir_ / "logs").string();
    h.handle_signals = false;  // the orchestrator has them
    host_ = std::make_unique<component_host>(env, h);
    thread_ = std::thread([this] { rc_ = host_->run(); ended_ = true; });
  }
  ~in_process_set() override { stop_all(5000ms); }

  std::optional<int> status(const std::string& name) override {
    if (killed_.count(name)) return signalled(SIGKILL);
    if (host_->crashed(name)) return scheduled_crash_exit;
    if (ended_)
      return host_->failed(name) ? code(exit_status::failed) : parse_service_id(name)->info().ends_run && rc_ != code(exit_status::failed) ? rc_.load() : 0;
    return std::nullopt;
  }
  std::optional<double> ended_at(const std::string& name) override { return host_->crashed_at(name); }
  void kill(const std::string& name) override {
    host_->kill(name);
    killed_.insert(name);
  }
  void restart(const std::string& name, std::optional<double>) override {
    host_->restart(name);
    killed_.erase(name);
  }
  void stop_all(std::chrono::milliseconds) override {
    if (!thread_.joinable()) return;
    host_->request_stop(SIGTERM);
    thread_.join();
  }
  fs::path log_of(const std::string& name) const override { return dir_ / "logs" / (name + ".log"); }

private:
  fs::path dir_;
  std::vector<std::string> names_;
  std::unique_ptr<component_host> host_;
  std::thread thread_;
  std::atomic<int> rc_{0};
  std::atomic<bool> ended_{false};
  std::set<std::string> killed_;
};

}  // namespace

std::vector<std::string> service_arguments(const service_options& so, const std::string& mode) {
  std::vector<std::string> common = {"--scenario", so.scenario_path, "--run-id", std::to_string(so.run_id), "--domain",
                                     std::to_string(so.domain), "--partition", so.partition, "--mode", mode,
                                     "--lease", fmt::format("{}", so.lease)};
  if (!so.dds_config.empty()) common.insert(common.end(), {"--dds-config", so.dds_config});
  if (so.rtf) common.insert(common.end(), {"--rtf", fmt::format("{}", *so.rtf)});
  if (so.duration) common.insert(common.end(), {"--duration", fmt::format("{}", *so.duration)});
  if (so.seed) common.insert(common.end(), {"--seed", std::to_string(*so.seed)});
  for (const std::string& set : so.overrides) common.insert(common.end(), {"--set", set});
  return common;
}

std::unique_ptr<service_set> start_processes(const set_options& o) { return std::make_unique<process_set>(o); }
std::unique_ptr<service_set> start_in_process(const set_options& o, run_env& env) {
  return std::make_unique<in_process_set>(o, env);
}

}  // namespace armada::svc
