#pragma once
/// In-process reference simulator (no transport). Every exchange step k (period `step`):
///   1. each plant's (q, qd) at t_k gives its end-effector state (x, xdot);
///   2. each controller reads its own joint state, its neighbours' end-effector states
///      and the leader sample at t_k, and computes tau_k;
///   3. each plant integrates [t_k, t_k+1) with tau_k held (RK4, `substep`), and each
///      controller integrates its adaptive law with explicit Euler over `step`.
/// With the distributed leader observer (`follower_setup::observer`, every follower or
/// none), step 2 uses follower i's own estimate of the leader (from v_i(k)) in place of the
/// leader sample, and in step 3 each follower advances v_i(k) -> v_i(k+1) from the
/// v_j(k) its neighbours published at step k and, only if b_i > 0, the leader's v(k).
/// Followers with b_i = 0 then never read the leader.
/// With scheduled crashes (`crash_schedule`, crashes.hpp) a service that is down sends
/// nothing; the others go on exactly as the DDS services do (plant i integrates step k
/// with the torque follower i sent at step k, or zero torque if none came; a follower
/// whose plant sent no state runs no law, only its observer).
/// The services run the same objects over DDS; only the transport differs.
/// With `threads` > 1 the followers' parts of each phase run on a step_pool: every input of
/// a phase is from the one before, so the result is bit-identical for any thread count.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "armada/controller.hpp"
#include "armada/crashes.hpp"
#include "armada/faults.hpp"
#include "armada/graph.hpp"
#include "armada/leader.hpp"
#include "armada/law.hpp"
#include "armada/nodes.hpp"
#include "armada/observer.hpp"
#include "armada/planar_arm.hpp"
#include "armada/plant.hpp"
#include "armada/sim_time.hpp"
#include "armada/step_pool.hpp"

namespace armada {

struct follower_setup {
  int id = 1;  ///< 1-based follower id (the leader is 0)
  arm_params arm;
  law_kind law = law_kind::paper;  ///< which law controls it (law.hpp); `controller` configures the paper's
  controller_config controller;
  pd_config pd;                    ///< law pd's gains
  composite_config composite;      ///< law composite's prediction-error term
  plugin_config plugin;            ///< law plugin's library and config
  Eigen::VectorXd q0, qd0, theta_hat0;
  missing_data missing;  ///< what the controller does when an input is missing (faults)
  /// What plant i does when its torque link delivers nothing new: hold the newest torque,
  /// or (age_limit past max_age, drop) apply zero torque. Only with faults.
  missing_data missing_torque;
  /// Set: the distributed leader observer (observer.hpp) replaces the leader sample in the
  /// law. Given for every follower or for none; needs a leader with an exosystem.
  std::optional<observer_gains> observer;
  plant_spec plant;  ///< which engine integrates this arm (builtin RK4 by default)
};


/// A new graph from simulated time `at` on (a multiple of the exchange step).
struct graph_change {
  sim_duration at;
  Eigen::MatrixXd adjacency;
  Eigen::VectorXd leader_weights;
};

struct simulation_config {
  sim_duration step = sim_duration::from_ns(1'000'000);   ///< exchange period
  sim_duration substep = sim_duration::from_ns(100'000);  ///< RK4 sub-step
  sim_duration duration = sim_duration::from_ns(60'000'000'000);
  Eigen::Vector2d gravity{0.0, 9.8};
  leader_config leader;
  Eigen::MatrixXd adjacency;      ///< N x N, a_ij
  Eigen::VectorXd leader_weights; ///< N, b_i
  std::vector<follower_setup> followers;
  std::vector<graph_change> graph_changes;  ///< in increasing `at`; each keeps a spanning tree
  fault_config faults;                      ///< communication faults on the links (none by default)
  crash_schedule crashes;                   ///< scheduled crashes of the leader, plants, followers (crashes.hpp)
  /// Builds each follower's plant; empty: make_builtin_plant (engine builtin only).
  plant_factory make_plant;
  /// Builds each follower's law; empty: make_law (no plugins).
  law_factory make_law;
};

/// x = f(q), xdot = J(q) qd. The one function every transport uses for the end-effector
/// state, so that in-process and distributed runs agree bit for bit.
void end_effector_state(arm_workspace& ws, Eigen::Ref<Eigen::MatrixXd> J_scratch, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Vector2d& x, Eigen::Vector2d& xdot);

/// What an observer sees of one follower at step k, before integration: what the plant
/// and the controller published at step k, or, for a service that is down (a scheduled
/// crash), the newest it published before (what a recorder holds).
struct follower_view {
  int id;
  const planar_arm* model;
  const Eigen::VectorXd* q;
  const Eigen::VectorXd* qd;
  const Eigen::Vector2d* x;       ///< end-effector position at t_k (from the plant state)
  const Eigen::Vector2d* xdot;    ///< end-effector velocity at t_k
  const Eigen::VectorXd* tau;     ///< the torque published for [t_k, t_k+1) (zeros before any)
  double sigma_min = 0.0;         ///< sigma_min(J(q)) of the joint state above
  bool singular = false;          ///< sigma_min below the controller's threshold
  const controller_output* out;   ///< the controller's last output (stale once diverged or down)
  const Eigen::VectorXd* parameters;  ///< the law's named parameters (the paper's: Theta_hat; law.hpp)
  const controller_law* law = nullptr;  ///< the law (its name and parameter names)
  std::optional<sim_time> diverged;  ///< set once the follower diverged (state then frozen)
  /// With the leader observer: the estimate of the leader used at t_k (else null).
  const leader_sample* estimate = nullptr;
};

class step_observer {
public:
  virtual ~step_observer() = default;
  virtual void on_step(std::int64_t k, sim_time t, const leader_sample& leader, std::span<const follower_view> followers) = 0;
};

class simulator {
public:
  /// Validates the configuration (with the observer also: every follower or none, a
  /// leader with an exosystem, no faults, and the discrete gain condition for every graph).
  /// Throws input_error naming what is wrong. `threads`: how many threads step the
  /// followers (1: the caller's only); a law plugin's instances are then called concurrently.
  explicit simulator(const simulation_config& cfg, int threads = 1);
  ~simulator();

  /// Number of exchange steps; observers see k = 0..steps() inclusive.
  std::int64_t steps() const { return steps_; }
  /// Runs the remaining steps.
  void run(step_observer* obs);
  /// Runs one exchange step; returns false once k = steps() has been observed.
  bool advance(step_observer* obs);
  const network_graph& graph() const { return graph_; }
  /// What an observer sees of each follower now (before the run: its initial state and law).
  std::span<const follower_view> followers() const { return views_; }
  /// With faults: every link's counts so far, "leader->i" / "j->i" (empty without faults).
  std::vector<std::pair<std::string, link_stats>> link_statistics() const;
private:
  struct follower;
  void setup_observers();
  /// Sets every follower's neighbours from graphs_[version] (a topology version).
  void apply_graph(std::size_t version);
  /// Follower i's controller starts again (a scheduled restart): initial Theta_hat, links, estimate.
  void restart_controller(std::size_t i);
  void update_views();
  /// Phase B of step k for follower i: its controller (and observer) on step k's inputs;
  /// then what a recorder sees of it at t.
  void step_controller(std::size_t i, std::int64_t k, const leader_sample* leader);
  void update_view(std::size_t i, sim_time t);
  /// Step k's phases A and B and the observer; phase C is left pending (adapt_pending_).
  bool step(step_observer* obs);
  /// Phase C of follower i: the law's update over the step, the observer's v_i(k + 1) published.
  void adapt(std::size_t i);
  /// Runs a pending phase C.
  void finish_step();
  simulation_config cfg_;
  network_graph graph_;
  std::unique_ptr<leader_trajectory> leader_;
  std::vector<std::unique_ptr<follower>> f_;
  std::vector<follower_view> views_;
  std::optional<exosystem> exo_;
  std::size_t graph_version_ = 0;
  std::vector<network_graph> graphs_;  // the initial graph and every change, in order
  leader_sample leader_published_;     // the newest leader sample sent (held while it is down)
  std::size_t next_change_ = 0;
  std::int64_t k_ = 0;
  std::int64_t steps_ = 0;
  bool adapt_pending_ = false;
  step_pool pool_;
};

/// The leader observer's configuration checks (see simulator::simulator); a no-op when no
/// follower has the observer. Throws input_error.
void validate_leader_observer(const simulation_config& cfg);

/// Checks step/substep/duration: positive, step a multiple of substep, duration a
/// multiple of step. Throws input_error.
void validate_timing(sim_duration step, sim_duration substep, sim_duration duration);

}  // namespace armada
