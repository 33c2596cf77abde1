#include "services.hpp"

namespace armada::svc {

const follower_setup& follower_of(const run_context& ctx, int id) {
  const auto& fs = ctx.sc().sim.followers;
  if (id < 1 || id > static_cast<int>(fs.size()))
    throw input_error("--id must be a follower id 1.." + std::to_string(fs.size()) + ", got " + std::to_string(id));
  return fs[static_cast<std::size_t>(id - 1)];
}

std::unique_ptr<component> make_component(run_context& ctx) {
  const auto [kind, id] = parse_service_name(ctx.name());
  if (kind == "leader") return make_leader_service(ctx);
  if (kind == "topology") return make_topology_service(ctx);
  if (kind == "logger") return make_logger_service(ctx);
  if (kind == "plant") return make_plant_service(ctx, id);
  if (kind == "follower") return make_follower_service(ctx, id);
  throw input_error("unknown service '" + ctx.name() + "'");
}

}  // namespace armada::svc
