// armada-follower: one service of a run (see README, "Services and topics").
#include "armada/services/service_main.hpp"
#include "armada/services/services.hpp"

int main(int argc, char** argv) {
  return armada::svc::service_main(argc, argv, "follower", armada::svc::needs::id, armada::svc::run_follower);
}
