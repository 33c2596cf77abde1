// Benchmark tool: stands in for every service of a lockstep run and publishes the run's
// per-step streams (leader, and per robot joint state, end-effector state, torque; the
// diagnostics at the output sample period) as fast as reliable KEEP_ALL delivery to the
// logger allows. Reliable flow control makes the writer wait when the logger lags, so
// the rate reached is what the logger sustains without loss.
//   armada_logger_blast --scenario F --run-id R --domain D --partition P [--duration S]
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <optional>
#include <thread>
#include <boost/asio/io_context.hpp>
#include <spdlog/spdlog.h>
#include <vector>

#include "armada/dds/dds.hpp"
#include "armada/services/context.hpp"
#include "armada/services/wire.hpp"

int main(int argc, char** argv) {
  CLI::App app{"publish a run's streams to its logger as fast as it takes them"};
  armada::svc::service_options o;
  double duration = 0;
  app.add_option("--scenario", o.scenario_path)->required();
  app.add_option("--run-id", o.run_id)->required();
  app.add_option("--domain", o.domain)->required();
  app.add_option("--partition", o.partition)->required();
  app.add_option("--duration", duration);
  bool batch = false;
  app.add_flag("--batch", batch, "Cyclone write batching: each writer sends 16 steps per datagram");
  CLI11_PARSE(app, argc, argv);
  if (duration > 0) o.duration = duration;
  if (batch) {
    armada::dds::loopback_options lo;
    lo.max_auto_participant_index = 60;
    lo.lease_duration = std::chrono::milliseconds(2000);
    lo.write_batch = true;
    o.dds_config = armada::dds::loopback_config_xml(lo);
  }
  o.mode = armada::time_mode::lockstep;
  try {
    using namespace armada;
    svc::run_env env(o);
    boost::asio::io_context no_status;  // it watches nothing
    svc::run_context ctx(env, "leader", spdlog::default_logger(), no_status.get_executor(), {});
    const std::size_t N = ctx.sc().sim.followers.size();
    const std::int64_t K = ctx.steps();
    // It stands in for every writer of the per-step state: topics straight from the
    // protocol's declarations (svc::topics), with their QoS, not as one service's ports.
    const auto q = env.qos(svc::qos_profile::state);
    dds::writer<armada_LeaderState> wl(ctx.pub(), ctx.topic(svc::topics::leader), q);
    std::vector<dds::writer<armada_JointState>> wj;
    std::vector<dds::writer<armada_EndEffectorState>> we;
    std::vector<dds::writer<armada_TorqueCommand>> wt;
    std::vector<dds::writer<armada_ControllerDiagnostics>> wd;
    for (std::size_t i = 1; i <= N; ++i) {
      wj.emplace_back(ctx.pub(), ctx.topic(svc::topics::joint_state, static_cast<int>(i)), q);
      we.emplace_back(ctx.pub(), ctx.topic(svc::topics::end_effector, static_cast<int>(i)), q);
      wt.emplace_back(ctx.pub(), ctx.topic(svc::topics::torque, static_cast<int>(i)), q);
      wd.emplace_back(ctx.pub(), ctx.topic(svc::topics::diagnostics, static_cast<int>(i)), q);
    }
    auto matched = [](auto& w) { return w.wait_for_matched(1, std::chrono::seconds(30)); };
    bool ok = matched(wl);
    for (std::size_t i = 0; i < N; ++i) ok = ok && matched(wj[i]) && matched(we[i]) && matched(wt[i]) && matched(wd[i]);
    if (!ok) {
      std::fprintf(stderr, "armada_logger_blast: the logger's readers were not found\n");
      return 1;
    }
    const std::int64_t sample_every = ctx.sc().output.sample_period / ctx.sc().sim.step;
    std::vector<double> x{1.0, 2.0}, v{0.1, 0.2};
    std::uint64_t sent = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::int64_t k = 0; k <= K; ++k) {
      const auto h = [&](std::uint32_t sender) {
        armada_SampleHeader hd = ctx.header(k);
        hd.sender_id = sender;
        return hd;
      };
      armada_LeaderState ls{};
      ls.header = h(0);
      dds::borrow(ls.x_d, std::span<const double>(x));
      dds::borrow(ls.xd_dot, std::span<const double>(v));
      dds::borrow(ls.xd_ddot, std::span<const double>(v));
      wl.write(ls);
      ++sent;
      for (std::size_t i = 0; i < N; ++i) {
        const auto id = static_cast<std::uint32_t>(i + 1);
        const std::vector<double> qv(ctx.sc().sim.followers[i].arm.links.size(), 0.3);
        armada_JointState js{};
        js.header = h(id);
        js.id = id;
        dds::borrow(js.q, std::span<const double>(qv));
        dds::borrow(js.q_dot, std::span<const double>(qv));
        wj[i].write(js);
        armada_EndEffectorState es{};
        es.header = h(id);
        es.id = id;
        dds::borrow(es.x, std::span<const double>(x));
        dds::borrow(es.x_dot, std::span<const double>(v));
        we[i].write(es);
        armada_TorqueCommand tc{};
        tc.header = h(id);
        tc.id = id;
        dds::borrow(tc.tau, std::span<const double>(qv));
        wt[i].write(tc);
        sent += 3;
        if (k % sample_every == 0 || k == K) {
          armada_ControllerDiagnostics d{};
          d.header = h(id);
          d.id = id;
          dds::borrow(d.e, std::span<const double>(x));
          wd[i].write(d);
          ++sent;
        }
      }
      if (batch && (k % 16 == 15 || k == K)) {  // one datagram per writer every 16 steps
        wl.flush();
        for (std::size_t i = 0; i < N; ++i) wj[i].flush(), we[i].flush(), wt[i].flush(), wd[i].flush();
      }
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("sent %llu samples in %.3f s: %.0f samples/s\n", static_cast<unsigned long long>(sent), wall,
                static_cast<double>(sent) / wall);
    std::fflush(stdout);
    // Keep the writers until the logger has everything (it exits when it recorded step K).
    // (the benchmark script stops it with SIGTERM)
    for (int i = 0; i < 600; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armada_logger_blast: %s\n", e.what());
    return 2;
  }
}
