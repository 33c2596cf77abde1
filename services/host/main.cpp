// armada-host: any set of a run's services in one process (see docs/architecture.md, "Process layouts").
#include "armada/services/host.hpp"

int main(int argc, char** argv) { return armada::svc::host_main(argc, argv, std::nullopt); }
