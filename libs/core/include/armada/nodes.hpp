#pragma once
/// The per-step core of a run: one plant node per robot and one follower node per
/// controller. `armada simulate` (simulator.hpp) is a loop over these nodes, and the DDS
/// services call the same nodes with what the transport delivered, so the step sequence
/// exists once and both agree bit for bit.
///
/// Exchange step k of follower i (period `step`):
///   1. plant i publishes its state at t_k: (q, qd) and, from plant_node::end_effector,
///      (x, xdot);
///   2. follower i computes tau_k (follower_node::compute) from its own joint state, its
///      neighbours' end-effector states and the leader sample of step k (or, with the
///      distributed leader observer, its own estimate of the leader);
///   3. plant i integrates [t_k, t_k+1) with tau_k held (plant_node::step), follower i
///      integrates its adaptive law over the step (follower_node::adapt) and, with the
///      observer, advances v_i(k) -> v_i(k+1) (follower_node::advance_observer) from the
///      v_j(k) its neighbours published at step k and the leader's v(k) if b_i > 0.
/// Controller and plant never know each other: they meet only through these values.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "armada/controller.hpp"
#include "armada/faults.hpp"
#include "armada/graph.hpp"
#include "armada/leader.hpp"
#include "armada/observer.hpp"
#include "armada/planar_arm.hpp"
#include "armada/plant.hpp"
#include "armada/sim_time.hpp"

namespace armada {

struct follower_setup;

/// The robot of follower i: its dynamics (eq. 1), its end-effector state, divergence.
class plant_node {
public:
  /// The plant is built by `make_plant` (empty: make_builtin_plant, engine builtin only).
  /// Throws input_error on an arm, initial state or plant spec that does not fit.
  plant_node(const follower_setup& s, const Eigen::Vector2d& gravity, const plant_factory& make_plant = {});
  plant_node(const plant_node&) = delete;
  plant_node& operator=(const plant_node&) = delete;

  /// x = f(q), xdot = J(q) qd at the current state [m, m/s]. No allocation.
  void end_effector(Eigen::Vector2d& x, Eigen::Vector2d& xdot);

  enum class outcome {
    stepped,   ///< integrated over the step
    halted,    ///< not integrated: diverged before, or its controller diverged (it stops for good)
    diverged,  ///< diverged during this step (non-finite state, |qd| too large): stops for good
  };
  /// Integrates one exchange step `dt` in RK4 sub-steps `substep` with `tau` (n) held.
  /// `controller_diverged`: the controller stopped; the plant stops with it, as a drive
  /// whose command went bad would.
  outcome step(const Eigen::Ref<const Eigen::VectorXd>& tau, bool controller_diverged, sim_duration dt, sim_duration substep);
  bool diverged() const { return diverged_; }
  /// Back to the initial state, not diverged (a restarted plant).
  void reset();

  const Eigen::VectorXd& q() const { return plant_->q(); }
  const Eigen::VectorXd& qd() const { return plant_->qd(); }
  const planar_arm& model() const { return model_; }
  int dof() const { return model_.dof(); }

private:
  planar_arm model_;
  std::unique_ptr<plant_engine> plant_;
  Eigen::VectorXd q0_, qd0_;
  arm_workspace ws_;
  Eigen::MatrixXd J_;
  bool diverged_ = false;
};

/// One neighbour's end-effector sample for the current step, as the transport delivered it.
struct neighbour_sample {
  const Eigen::Vector2d* x = nullptr;   ///< null: nothing arrived (a lost peer): its term drops out
  const Eigen::Vector2d* xd = nullptr;
  std::int64_t sent = 0;                ///< the step it was sent at
};

/// The controller of follower i: the adaptive law, its inputs' links (fault model and
/// missing-data policy), the optional leader observer, divergence.
class follower_node {
public:
  /// `exo`: the leader's exosystem (needed with follower_setup::observer). `with_links`:
  /// the inputs go through the fault model's links (always with faults; the services also
  /// without, so that a lost peer's term drops out under the follower's missing-data rule:
  /// without faults the links pass every sample through unchanged). Throws input_error.
  follower_node(const follower_setup& s, const Eigen::Vector2d& gravity, const fault_config& faults, sim_duration step,
                bool with_links, const std::optional<exosystem>& exo);
  follower_node(const follower_node&) = delete;
  follower_node& operator=(const follower_node&) = delete;

  int id() const { return id_; }
  const planar_arm& model() const { return model_; }
  int dof() const { return model_.dof(); }

  /// A topology version: the neighbours (0-based indices, weights a_ij) and b_i.
  void set_graph(std::span<const neighbour> nbs, double b);
  const std::vector<neighbour>& neighbours() const { return nbs_; }
  double leader_weight() const { return b_; }

  /// Step k, part 1: tau_k (compute().tau) from the joint state (q, qd) of step k, the
  /// neighbours' samples `nbs` (nbs[m] for neighbours()[m]) and the leader's sample
  /// `leader` sent at step `leader_sent` (null: none arrived or not subscribed; with the
  /// observer the law uses the own estimate). `plant_diverged`: the plant stopped, so
  /// does the controller. Once diverged (also when this call finds a non-finite output,
  /// see diverged()), returns the last output unchanged. No allocation after warm-up.
  const controller_output& compute(std::int64_t k, const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const Eigen::Ref<const Eigen::VectorXd>& qd, bool plant_diverged,
                                   std::span<const neighbour_sample> nbs, const leader_sample* leader,
                                   std::int64_t leader_sent);
  /// The controller diverged (non-finite output) or stopped with its plant.
  bool diverged() const { return diverged_; }
  /// The step at which compute() found the output non-finite (none if it never did).
  std::optional<std::int64_t> diverged_at() const { return diverged_at_; }
  /// Step k, part 2: Theta_hat over the step from the last compute (none once diverged).
  void adapt(sim_duration dt);
  const controller_output& last() const { return ctrl_.last(); }
  const Eigen::VectorXd& theta_hat() const { return ctrl_.theta_hat(); }

  // The distributed leader observer (follower_setup::observer).
  bool observes() const { return obs_.has_value(); }
  /// v_i(k): what follower i publishes at step k (before advance_observer of step k).
  const exo_vector& estimate_state() const { return obs_->state(); }
  /// The estimate of the leader from v_i(k), as the law uses it at step k.
  leader_sample estimate() const { return obs_->estimate(); }
  /// Step k, part 3: v_i(k) -> v_i(k+1) from the neighbours' v_j(k) and, if `leader_v` is
  /// set and b_i > 0, the leader's v(k). Runs on after the arm diverged (the observer
  /// does not depend on it and keeps serving its neighbours).
  void advance_observer(std::span<const neighbour_estimate> nbs, const exo_vector* leader_v);

  /// What the links did with each sample offered in the last compute (for the fault log).
  struct offer {
    std::int64_t sent;          ///< the step it was sent at
    std::uint32_t from;         ///< 0: the leader, j: neighbour j (1-based)
    follower_links::outcome outcome;
  };
  std::span<const offer> offers() const { return offers_; }
  /// Per link ("leader->i", "j->i") what the fault model did (empty without links).
  std::vector<std::pair<std::string, link_stats>> link_statistics() const;
  bool has_links() const { return links_.has_value(); }

private:
  int id_;
  planar_arm model_;
  adaptive_controller ctrl_;
  std::optional<leader_observer> obs_;
  std::optional<follower_links> links_;
  std::vector<neighbour> nbs_;
  double b_ = 0.0;
  std::vector<neighbour_state> inbox_;
  std::vector<std::int64_t> offered_;  // per 1-based sender (0: the leader): the last step offered
  std::vector<offer> offers_;
  bool diverged_ = false;
  std::optional<std::int64_t> diverged_at_;
};

}  // namespace armada
