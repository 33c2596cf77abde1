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
#include "armada/law.hpp"
#include "armada/leader.hpp"
#include "armada/observer.hpp"
#include "armada/planar_arm.hpp"
#include "armada/plant.hpp"
#include "armada/sim_time.hpp"

namespace armada {

struct follower_setup;

/// What a link did with one sample offered to it at a step (for the fault log).
struct link_offer {
  std::int64_t sent;    ///< the step it was sent at
  std::uint32_t from;   ///< 0: the leader, j: plant or follower j (1-based)
  link_kind kind;
  link_outcome outcome;
};

/// The robot of follower i: its dynamics (eq. 1), its end-effector state, divergence.
class plant_node {
public:
  /// The plant is built by `make_plant` (empty: make_builtin_plant, engine builtin only).
  /// With `faults` that name its torque link (fault_config::covers), its torque comes
  /// through that link (faults.hpp) under follower_setup::missing_torque. Throws input_error on an arm, initial
  /// state or plant spec that does not fit.
  plant_node(const follower_setup& s, const Eigen::Vector2d& gravity, const plant_factory& make_plant = {},
             const fault_config* faults = nullptr, sim_duration step = sim_duration::from_ns(1'000'000));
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
  /// Plant step k (k > its first step): integrates [t_k-1, t_k) with the torque its
  /// controller sent (`sent`, of step `sent_step` = k - 1 in lockstep; null: none came),
  /// through its torque link if it has one; none to apply (missing under the policy, or
  /// `controller_down`: its controller is down by the crash schedule): zero torque, as a
  /// drive's safe torque off. No allocation.
  outcome advance(std::int64_t k, const torque_sample* sent, std::int64_t sent_step, bool controller_down, sim_duration dt,
                  sim_duration substep);
  bool diverged() const { return diverged_; }
  /// What its torque link did in the last advance (empty without one).
  std::span<const link_offer> offers() const { return offers_; }
  std::vector<std::pair<std::string, link_stats>> link_statistics() const;
  bool has_links() const { return links_.has_value(); }
  /// Back to the initial state, not diverged, its torque link new (a restarted plant).
  void reset();

  const Eigen::VectorXd& q() const { return plant_->q(); }
  const Eigen::VectorXd& qd() const { return plant_->qd(); }
  const planar_arm& model() const { return model_; }
  int dof() const { return model_.dof(); }

private:
  int id_;
  planar_arm model_;
  std::unique_ptr<plant_engine> plant_;
  Eigen::VectorXd q0_, qd0_;
  arm_workspace ws_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd zero_;
  const fault_config* faults_ = nullptr;
  missing_data missing_torque_;
  sim_duration step_;
  std::optional<plant_links> links_;
  std::int64_t offered_ = -1;
  std::vector<link_offer> offers_;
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
  /// The law is built by `make` (empty: make_law, no plugins).
  follower_node(const follower_setup& s, const Eigen::Vector2d& gravity, const fault_config& faults, sim_duration step,
                bool with_links, const std::optional<exosystem>& exo, const law_factory& make = {});
  follower_node(const follower_node&) = delete;
  follower_node& operator=(const follower_node&) = delete;

  int id() const { return id_; }
  const planar_arm& model() const { return model_; }
  int dof() const { return model_.dof(); }

  /// A topology version: the neighbours (0-based indices, weights a_ij) and b_i.
  void set_graph(std::span<const neighbour> nbs, double b);
  const std::vector<neighbour>& neighbours() const { return nbs_; }
  double leader_weight() const { return b_; }

  /// Step k, part 1: what follower i sends at step k, from its plant's joint state of step
  /// k as sent (`own`; null: none was sent, its plant is down: nothing is sent, null is
  /// returned), the neighbours' samples `nbs` (nbs[m] for neighbours()[m]) and the
  /// leader's sample `leader` sent at step `leader_sent` (null: none arrived or not
  /// subscribed; with the observer the law uses the own estimate). Through a faulty joint
  /// link the law may use an older state, or none under the missing-data policy: then it
  /// sends zero torque and does not adapt (ran() is false). A diverged plant stops the
  /// controller. Once diverged (also when this call finds a non-finite output, see
  /// diverged()), returns the last output unchanged. No allocation after warm-up.
  const controller_output* compute(std::int64_t k, const joint_sample* own, std::span<const neighbour_sample> nbs,
                                   const leader_sample* leader, std::int64_t leader_sent);
  /// The law ran at the last compute (its output is new; adapt() integrates it).
  bool ran() const { return ran_; }
  /// The controller diverged (non-finite output) or stopped with its plant.
  bool diverged() const { return diverged_; }
  /// The step at which compute() found the output non-finite (none if it never did).
  std::optional<std::int64_t> diverged_at() const { return diverged_at_; }
  /// Step k, part 2: the law's internal state (the paper's Theta_hat) over the step from
  /// the last compute (none once diverged, or if the law did not run).
  void adapt(sim_duration dt);
  const controller_output& last() const { return law_->last(); }
  /// The law (law.hpp) and its named parameters (the paper's: Theta_hat).
  const controller_law& law() const { return *law_; }
  const Eigen::VectorXd& parameters() const { return law_->parameters(); }

  // The distributed leader observer (follower_setup::observer).
  bool observes() const { return obs_.has_value(); }
  /// v_i(k): what follower i publishes at step k (before advance_observer of step k).
  const exo_vector& estimate_state() const { return obs_->state(); }
  /// The estimate of the leader from v_i(k), as the law uses it at step k.
  leader_sample estimate() const { return obs_->estimate(); }
  /// Step k, part 3: v_i(k) -> v_i(k+1) from the neighbours' estimates sent for step k
  /// (ests[m] for neighbours()[m]; null: none came) and, if b_i > 0, the leader's sample
  /// of step k (null: none), both through their links (faults, the missing-data policy)
  /// when it has links, else a neighbour's newest estimate is held. Runs on after the arm
  /// diverged and while its plant is down (the observer keeps serving its neighbours).
  void advance_observer(std::int64_t k, std::span<const exo_vector* const> ests, const leader_sample* leader,
                        std::int64_t leader_sent);

  using offer = link_offer;
  /// What the links did with each sample offered at the last step (for the fault log).
  std::span<const offer> offers() const { return offers_; }
  /// Per link ("leader->i", "j->i") what the fault model did (empty without links).
  std::vector<std::pair<std::string, link_stats>> link_statistics() const;
  bool has_links() const { return links_.has_value(); }

private:
  /// Whether a sample of `link` (0: the leader, j: neighbour j) sent at `sent` is new.
  bool fresh(std::size_t link, std::int64_t sent);
  int id_;
  planar_arm model_;
  std::unique_ptr<controller_law> law_;
  std::optional<leader_observer> obs_;
  std::optional<follower_links> links_;
  std::vector<neighbour> nbs_;
  double b_ = 0.0;
  std::vector<neighbour_state> inbox_;
  std::vector<std::int64_t> offered_;      // per 1-based sender (0: the leader): the last step offered
  std::vector<std::int64_t> offered_est_;  // per 1-based neighbour: its last estimate offered
  std::int64_t offered_joint_ = -1;
  std::vector<offer> offers_;
  std::int64_t offers_step_ = -1;          // the step offers_ is about
  controller_output idle_;                 // zero torque: no usable joint state
  std::vector<neighbour_estimate> est_in_;
  std::vector<std::optional<exo_vector>> held_est_;  // without links: per 1-based neighbour, its newest
  bool ran_ = false;
  bool diverged_ = false;
  std::optional<std::int64_t> diverged_at_;
};

}  // namespace armada
