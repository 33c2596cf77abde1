// Test tool: joins a live run and publishes malformed JointState samples for follower
// `--id`, one of each kind the services must reject. Usage:
//   armada_inject --domain D --partition P --run-id R --id I --dof N [--step S]
#include <CLI/CLI.hpp>

#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "armada/dds/dds.hpp"
#include "armada/services/context.hpp"

int main(int argc, char** argv) {
  CLI::App app{"publish malformed samples into a run"};
  int domain = 0, id = 1, dof = 3;
  std::string partition;
  std::uint64_t run_id = 0;
  app.add_option("--domain", domain)->required();
  app.add_option("--partition", partition)->required();
  app.add_option("--run-id", run_id)->required();
  app.add_option("--id", id)->required();
  app.add_option("--dof", dof)->required();
  CLI11_PARSE(app, argc, argv);

  armada::svc::service_options o;
  o.domain = domain;
  armada::dds::domain d(domain, armada::svc::dds_config_of(o));
  armada::dds::participant pp(d);
  armada::dds::publisher pub(pp, partition);
  armada::dds::topic<armada_JointState> tp(pp, "JointState_" + std::to_string(id));
  // QoS as the services offer it (a writer offering less liveliness than readers request would not match).
  armada::dds::writer<armada_JointState> w(pub, tp, armada::dds::qos().reliable().keep_all().liveliness_automatic(std::chrono::seconds(1)));
  if (!w.wait_for_matched(2, std::chrono::seconds(20))) {
    std::fprintf(stderr, "armada_inject: the run's readers were not found\n");
    return 1;
  }
  std::vector<double> good(static_cast<std::size_t>(dof), 0.1), bad = good, short_v(static_cast<std::size_t>(dof - 1), 0.1);
  bad[0] = std::numeric_limits<double>::quiet_NaN();
  auto send = [&](std::uint64_t run, std::uint32_t sender, std::uint32_t key, std::uint64_t step, const std::vector<double>& q) {
    armada_JointState s{};
    s.header.run_id = run;
    s.header.sender_id = sender;
    s.header.step = step;
    s.id = key;
    armada::dds::borrow(s.q, std::span<const double>(q));
    armada::dds::borrow(s.q_dot, std::span<const double>(good));
    w.write(s);
  };
  const auto uid = static_cast<std::uint32_t>(id);
  send(run_id, uid, uid, 1'000'000, bad);                // not_finite
  send(run_id, uid, uid, 1'000'001, short_v);            // wrong_dimension
  send(run_id + 1, uid, uid, 1'000'002, good);           // other_run
  send(run_id, uid + 1000, uid, 1'000'003, good);        // unknown_sender
  send(run_id, uid, uid, 0, good);                       // step_backwards (the plant is past step 0)
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let reliable delivery finish
  std::printf("armada_inject: sent 5 malformed samples to JointState_%d\n", id);
  return 0;
}
