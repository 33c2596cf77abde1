// Test tool: a participant that tries to take part in a run without valid credentials (a
// DDS Security identity from a CA the run does not trust, or no security at all). For
// `--seconds` it publishes TorqueCommand_<id> samples that look like follower <id>'s
// (same run id, sender id and key, huge torques, every step from 0) and reads
// JointState_<id>; then it prints one JSON line:
//   {"torque_readers_matched": max seen, "joint_writers_matched": max seen,
//    "joint_states_received": n, "torques_written": n}
// Usage: armada_rogue --domain D --partition P --run-id R --id I --dof N --seconds S [--dds-config XML|URI]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "armada/dds/dds.hpp"
#include "armada/services/context.hpp"

int main(int argc, char** argv) {
  CLI::App app{"try to join a run without valid credentials"};
  int domain = 0, id = 1, dof = 3;
  double seconds = 10;
  std::string partition, config;
  std::uint64_t run_id = 0;
  app.add_option("--domain", domain)->required();
  app.add_option("--partition", partition)->required();
  app.add_option("--run-id", run_id)->required();
  app.add_option("--id", id)->required();
  app.add_option("--dof", dof)->required();
  app.add_option("--seconds", seconds)->required();
  app.add_option("--dds-config", config, "Cyclone XML or file URI (default: the unsecured loopback one)");
  CLI11_PARSE(app, argc, argv);

  std::size_t readers = 0, writers = 0, received = 0, written = 0, write_errors = 0;
  std::string error;
  try {
    armada::svc::service_options o;
    o.domain = domain;
    o.dds_config = config;
    armada::dds::domain d(domain, armada::svc::dds_config_of(o));
    armada::dds::participant pp(d);
    armada::dds::publisher pub(pp, partition);
    armada::dds::subscriber sub(pp, partition);
    armada::dds::topic<armada_TorqueCommand> tt(pp, "TorqueCommand_" + std::to_string(id));
    armada::dds::topic<armada_JointState> jt(pp, "JointState_" + std::to_string(id));
    // QoS as the services use them (an offer below the request would not match anyway).
    const auto q = armada::dds::qos().reliable().keep_all().liveliness_automatic(std::chrono::milliseconds(500));
    armada::dds::writer<armada_TorqueCommand> w(pub, tt, q);
    armada::dds::reader<armada_JointState> r(sub, jt, armada::dds::qos().reliable().keep_all());
    armada::dds::sample_buffer<armada_JointState> buf(64);
    std::vector<double> tau(static_cast<std::size_t>(dof), 1e4);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    std::uint64_t step = 0;
    while (std::chrono::steady_clock::now() < until) {
      readers = std::max(readers, w.matched_count());
      writers = std::max(writers, r.matched_count());
      armada_TorqueCommand s{};
      s.header.run_id = run_id;
      s.header.sender_id = static_cast<std::uint32_t>(id);
      s.header.step = step++;
      s.id = static_cast<std::uint32_t>(id);
      armada::dds::borrow(s.tau, std::span<const double>(tau));
      try {
        w.write(s);
        ++written;
      } catch (const std::exception&) {
        ++write_errors;  // e.g. a reliable reader that stopped acknowledging (a plant that died)
      }
      while (r.take(buf) > 0)
        for (std::size_t i = 0; i < buf.size(); ++i) received += buf.valid(i) ? 1 : 0;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  } catch (const std::exception& e) {
    // A participant whose own credentials do not validate is refused at creation; a writer
    // the local permissions do not allow, likewise.
    error = e.what();
    std::replace(error.begin(), error.end(), '"', '\'');
  }
  std::printf("{\"torque_readers_matched\": %zu, \"joint_writers_matched\": %zu, \"joint_states_received\": %zu, "
              "\"torques_written\": %zu, \"write_errors\": %zu%s%s%s}\n",
              readers, writers, received, written, write_errors, error.empty() ? "" : ", \"error\": \"", error.c_str(),
              error.empty() ? "" : "\"");
  return 0;
}
