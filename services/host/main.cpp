// armada-host: any set of a run's services in one process (see README, "Layouts").
#include "armada/services/host.hpp"

int main(int argc, char** argv) { return armada::svc::host_main(argc, argv, "host"); }
