// armada-leader: one service of a run (see README, "Services and topics").
#include "armada/services/service_main.hpp"
#include "armada/services/services.hpp"

int main(int argc, char** argv) {
  return armada::svc::service_main(argc, argv, "leader", armada::svc::needs::nothing, armada::svc::run_leader);
}
