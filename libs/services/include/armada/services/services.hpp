#pragma once
/// The five services of a run. Each function runs one service until the run is complete
/// (lockstep) or its duration has passed (realtime) and then until SIGINT/SIGTERM (the
/// topology, the leader, plants and followers keep serving late joiners and the logger);
/// the logger returns once it has written its outputs. Returns the process exit code.
#include "armada/services/context.hpp"

namespace armada::svc {

int run_leader(const service_options& o);
int run_plant(const service_options& o);
int run_follower(const service_options& o);
int run_topology(const service_options& o);
int run_logger(const service_options& o);

}  // namespace armada::svc
