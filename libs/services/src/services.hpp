#pragma once
/// The five services as components (runtime/component.hpp), and what several of them use.
/// Each service lives in its own folder; make_component picks one by name.
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "armada/services/wire.hpp"
#include "armada/simulator.hpp"
#include "runtime/component.hpp"
#include "runtime/protocol.hpp"

namespace armada::svc {

std::unique_ptr<component> make_leader_service(run_context& ctx);
std::unique_ptr<component> make_topology_service(run_context& ctx);
std::unique_ptr<component> make_plant_service(run_context& ctx, int id);
std::unique_ptr<component> make_follower_service(run_context& ctx, int id);
std::unique_ptr<component> make_logger_service(run_context& ctx);
/// The component for the context's service name ("plant-2" -> make_plant_service(ctx, 2)).
std::unique_ptr<component> make_component(run_context& ctx);

/// Whether writer `p` is matched with every reader the catalog lists for its topic (in
/// lockstep nothing may be written before: a volatile sample written before a reader
/// matched would never reach it). Logs now and then while it waits.
/// Readers are told apart by the tags they carry (run_context::readers_matched), at the
/// step the context is asked for (its first step, or a step at which a reader rejoins).
template <class T>
bool all_readers_matched(run_context& ctx, const out_port<T>& p) {
  const auto& w = p.writer();
  const std::string& topic = p.topic();
  if (ctx.readers_matched(w, topic, ctx.match_step(), ctx.match_rejoining())) return true;
  static thread_local steady_clock::time_point last_report{};
  if (steady_clock::now() - last_report > std::chrono::seconds(5)) {
    ctx.log().info("waiting for the readers of {} at step {} ({} listed, {} matched)", topic, ctx.match_step(),
                   ctx.cat().reader_count(topic), w.matched_count());
    last_report = steady_clock::now();
  }
  return false;
}

/// The follower setup of robot `id` (1..N). Throws input_error.
const follower_setup& follower_of(const run_context& ctx, int id);

/// A restart joins where the run is: once every queue that `for_each_queue(fn)` visits has
/// data, or `patience` has passed since the join began, the first step they all have (the
/// newest of their oldest steps), at least `from`; none while it still waits.
template <class ForEach>
std::optional<std::int64_t> first_step_with_data(const join_point& at, steady_clock::duration patience, std::int64_t from,
                                                 ForEach&& for_each_queue) {
  bool have_all = true;
  for_each_queue([&](const auto& q) { have_all = have_all && !q.empty(); });
  if (!have_all && at.waited < patience) return std::nullopt;
  for_each_queue([&](const auto& q) {
    if (q.oldest_step()) from = std::max(from, static_cast<std::int64_t>(*q.oldest_step()));
  });
  return from;
}

}  // namespace armada::svc
