// A controller law from a shared library (include/armada/law_plugin.h) behind controller_law.
#include "armada/plugin_law.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "armada/error.hpp"
#include "armada/law_plugin.h"
#include "armada/simulator.hpp"

namespace armada {
namespace {

/// "follower 3: law plugin /x/liblaw.so: " — the start of every message about it.
std::string who(const follower_setup& s) { return "follower " + std::to_string(s.id) + ": law plugin " + s.plugin.library + ": "; }

/// The message a plugin wrote (NUL-terminated within the buffer whatever it did).
std::string message(std::array<char, 512>& buf) {
  buf.back() = '\0';
  return buf[0] != '\0' ? std::string(buf.data()) : std::string("(no message)");
}

/// One dlopen of the library (dlclose when the last law of it goes).
std::shared_ptr<void> open_library(const follower_setup& s) {
  void* h = dlopen(s.plugin.library.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    const char* e = dlerror();
    throw input_error(who(s) + "cannot be loaded (" + (e ? e : "dlopen failed") + ")");
  }
  return {h, [](void* p) { dlclose(p); }};
}

const armada_law_api& entry(void* handle, const follower_setup& s) {
  void* sym = dlsym(handle, ARMADA_LAW_ENTRY_SYMBOL);
  if (!sym) throw input_error(who(s) + "does not export " ARMADA_LAW_ENTRY_SYMBOL " (include/armada/law_plugin.h)");
  armada_law_entry_fn fn = nullptr;
  static_assert(sizeof(fn) == sizeof(sym));
  std::memcpy(&fn, &sym, sizeof fn);  // (object to function pointer, as POSIX allows)
  const armada_law_api* api = fn();
  if (!api) throw input_error(who(s) + ARMADA_LAW_ENTRY_SYMBOL "() returned no function table");
  if (api->abi_version != ARMADA_LAW_ABI_VERSION)
    throw input_error(who(s) + "is built for law plugin ABI version " + std::to_string(api->abi_version) + ", this armada has version " +
                      std::to_string(ARMADA_LAW_ABI_VERSION) + " (rebuild it with this armada's include/armada/law_plugin.h)");
  const std::pair<const void*, const char*> fns[] = {
      {reinterpret_cast<const void*>(api->create), "create"},
      {reinterpret_cast<const void*>(api->compute), "compute"},
      {reinterpret_cast<const void*>(api->advance), "advance"},
      {reinterpret_cast<const void*>(api->reset), "reset"},
      {reinterpret_cast<const void*>(api->num_parameters), "num_parameters"},
      {reinterpret_cast<const void*>(api->parameter_name), "parameter_name"},
      {reinterpret_cast<const void*>(api->parameters), "parameters"},
      {reinterpret_cast<const void*>(api->destroy), "destroy"}};
  for (const auto& [p, name] : fns)
    if (!p) throw input_error(who(s) + "its function table has no " + name);
  if (!api->name || api->name[0] == '\0') throw input_error(who(s) + "its function table has no name");
  return *api;
}

class plugin_law final : public controller_law {
public:
  plugin_law(const planar_arm& model, const follower_setup& s)
      : who_(who(s)), lib_(open_library(s)), api_(entry(lib_.get(), s)), name_(api_.name), ws_(model) {
    const int n = model.dof();
    arm_.follower = static_cast<std::uint32_t>(s.id);
    arm_.dof = static_cast<std::uint32_t>(n);
    arm_.link_lengths = model.lengths().data();
    arm_.gravity[0] = model.gravity()[0];
    arm_.gravity[1] = model.gravity()[1];
    arm_.num_params = static_cast<std::uint32_t>(s.theta_hat0.size());
    arm_.theta_nominal = s.theta_hat0.data();
    std::array<char, 512> err{};
    law_ = api_.create(s.plugin.config.c_str(), &arm_, err.data(), err.size());
    if (!law_) throw input_error(who_ + "refused its config: " + message(err));
    const std::uint32_t np = api_.num_parameters(law_);
    if (np > 4096) {
      api_.destroy(law_);
      throw input_error(who_ + "reports " + std::to_string(np) + " parameters (at most 4096)");
    }
    for (std::uint32_t k = 0; k < np; ++k) {
      const char* nm = api_.parameter_name(law_, k);
      names_.emplace_back(nm && nm[0] ? nm : "parameter[" + std::to_string(k) + "]");
    }
    // The law's name travels as IDL string<64>, the parameter names joined by commas
    // (ControllerDiagnostics): refuse what would be cut or split.
    auto bad_name = [](const std::string& nm) {
      return nm.size() > 64 || std::any_of(nm.begin(), nm.end(), [](char c) { return c == ',' || static_cast<unsigned char>(c) < 0x20; });
    };
    if (bad_name(name_) || std::any_of(names_.begin(), names_.end(), bad_name)) {
      api_.destroy(law_);
      throw input_error(who_ + "its name and parameter names must be at most 64 bytes, without commas or control characters");
    }
    values_.setZero(static_cast<Eigen::Index>(np));
    out_.set_zero(n, 0);
    J_.setZero(2, n);
    nbs_.reserve(16);
  }
  ~plugin_law() override { api_.destroy(law_); }
  plugin_law(const plugin_law&) = delete;
  plugin_law& operator=(const plugin_law&) = delete;

  law_kind kind() const override { return law_kind::plugin; }
  std::string_view name() const override { return name_; }

  const controller_output& compute(const controller_input& in) override {
    controller_output& o = out_;
    const Eigen::Vector2d epsd = task_space_terms(ws_, in, o, J_);
    armada_law_input ci{};
    ci.q = in.q.data();
    ci.qd = in.qd.data();
    ci.jacobian = J_.data();
    for (int a = 0; a < 2; ++a) {
      ci.x[a] = o.x[a];
      ci.xdot[a] = o.xdot[a];
      ci.eps[a] = o.eps[a];
      ci.eps_dot[a] = epsd[a];
      ci.x_d[a] = in.leader.x[a];
      ci.xd_d[a] = in.leader.xd[a];
      ci.xdd_d[a] = in.leader.xdd[a];
    }
    ci.leader_weight = in.leader_weight;
    nbs_.resize(in.neighbours.size());
    for (std::size_t j = 0; j < in.neighbours.size(); ++j) {
      const neighbour_state& nb = in.neighbours[j];
      nbs_[j] = {nb.weight, {nb.x[0], nb.x[1]}, {nb.xd[0], nb.xd[1]}};
    }
    ci.num_neighbours = static_cast<std::uint32_t>(nbs_.size());
    ci.neighbours = nbs_.data();
    std::array<char, 512> err{};
    if (api_.compute(law_, &ci, o.tau.data(), err.data(), err.size()) != 0)
      throw std::runtime_error(who_ + "compute failed: " + message(err));
    for (Eigen::Index a = 0; a < o.tau.size(); ++a)
      if (!std::isfinite(o.tau[a]))
        throw std::runtime_error(who_ + "compute gave a torque that is not finite (tau[" + std::to_string(a) + "] = " + std::to_string(o.tau[a]) + ")");
    o.s = in.qd;  // (the plugin's own variables are its parameters)
    o.singular = false;
    o.saturated = false;
    o.subtask_error = 0.0;
    return o;
  }
  void advance(sim_duration dt) override {
    std::array<char, 512> err{};
    if (api_.advance(law_, dt.seconds(), err.data(), err.size()) != 0) throw std::runtime_error(who_ + "advance failed: " + message(err));
  }
  void reset() override { api_.reset(law_); }
  const std::vector<std::string>& parameter_names() const override { return names_; }
  const Eigen::VectorXd& parameters() const override {
    if (values_.size() > 0) api_.parameters(law_, values_.data());
    return values_;
  }
  const controller_output& last() const override { return out_; }

private:
  std::string who_;
  std::shared_ptr<void> lib_;
  const armada_law_api& api_;
  std::string name_;
  arm_workspace ws_;
  armada_law_arm arm_{};
  void* law_ = nullptr;
  std::vector<std::string> names_;
  mutable Eigen::VectorXd values_;
  controller_output out_;
  Eigen::MatrixXd J_;
  std::vector<armada_law_neighbour> nbs_;
};

}  // namespace

std::unique_ptr<controller_law> make_plugin_law(const planar_arm& model, const follower_setup& s) {
  if (s.law != law_kind::plugin) throw std::logic_error("make_plugin_law: follower " + std::to_string(s.id) + " has law " + to_string(s.law));
  return std::make_unique<plugin_law>(model, s);
}

law_plugin_loader plugin_law_loader() {
  law_plugin_loader l;
  l.check = [](const follower_setup& s, const planar_arm& model) { static_cast<void>(make_plugin_law(model, s)); };
  l.make = make_plugin_law;
  return l;
}

}  // namespace armada
