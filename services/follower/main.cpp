// armada-follower: one service of a run in a process of its own (see docs/architecture.md, "Process layouts").
#include "armada/services/host.hpp"

int main(int argc, char** argv) { return armada::svc::host_main(argc, argv, armada::service_kind::follower); }
