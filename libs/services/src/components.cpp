#include "services.hpp"

namespace armada::svc {

const follower_setup& follower_of(const run_context& ctx, int id) {
  const auto& fs = ctx.sc().sim.followers;
  if (id < 1 || id > static_cast<int>(fs.size()))
    throw input_error("--id must be a follower id 1.." + std::to_string(fs.size()) + ", got " + std::to_string(id));
  return fs[static_cast<std::size_t>(id - 1)];
}

std::unique_ptr<component> make_component(run_context& ctx) {
  const auto id = parse_service_id(ctx.name());
  if (!id) throw input_error("unknown service '" + ctx.name() + "'");
  // The factory of each row of the service-kind table (armada/service_kind.hpp).
  switch (id->kind) {
    case service_kind::leader: return make_leader_service(ctx);
    case service_kind::topology: return make_topology_service(ctx);
    case service_kind::logger: return make_logger_service(ctx);
    case service_kind::plant: return make_plant_service(ctx, id->index);
    case service_kind::follower: return make_follower_service(ctx, id->index);
  }
  throw input_error("unknown service '" + ctx.name() + "'");
}

}  // namespace armada::svc
