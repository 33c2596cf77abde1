// armada_live_demo: a live server publishing synthetic armada data, for the JS and browser
// tests and for trying Foxglove or the page by hand.
//
//   armada_live_demo [--port 0] [--duration 5] [--step 0.001] [--rate 100] [--followers 2]
//                    [--realtime-factor 1] [--wait-subscribed] [--record FILE] [--stats FILE]
//
// Channels: LeaderState, EndEffectorState_i, JointState_i, TorqueCommand_i (cdr, the real
// XCDR2 bytes of the IDL types, as Cyclone DDS writes them: encapsulation D_CDR2_LE), the
// JSON snapshot channel armada/live, and armada/events. One message per channel per step k
// (log time k * step), paced at --realtime-factor (0: as fast as possible). Status messages:
// "demo started", one per simulated second, a warning at t = 1 s, "demo finished".
//
// Prints one JSON line when listening ({"port", "url", "page", "channels"}), and one at the
// end ({"published": {topic: count}, "stats": server stats}). --record writes every CDR
// message published, one JSON line each ({"topic", "log_time", "value"}), for checking what
// a client decoded. Exit 0; 1 if --wait-subscribed timed out (30 s); 2 on bad arguments.
#include <CLI/CLI.hpp>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>
#include <thread>

#include "armada/dds/cdr.hpp"
#include "armada/dds/sequence.hpp"
#include "armada/dds/types.hpp"
#include "armada/idl_text.h"
#include "armada/live/server.hpp"
#include "armada/live/snapshot.hpp"
#include "armada/live/stats_json.hpp"

namespace {

using json = nlohmann::json;
constexpr std::uint64_t run_id = 42;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

// XCDR2 bytes of `sample` as Cyclone DDS sends them for an @appendable type: encapsulation
// D_CDR2_LE (00 09), options carrying the padding count, DHEADER + members, zero padding to 4.
template <class T>
void encode(const T& sample, std::vector<std::byte>& out) {
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 0, 2);
  dds_stream_writeLE(&os, reinterpret_cast<const char*>(&sample), armada::dds::topic_traits<T>::descriptor->m_ops);
  const std::uint32_t n = os.x.m_index;
  const std::uint32_t pad = (4 - n % 4) % 4;
  out.assign(4 + n + pad, std::byte{0});
  out[1] = std::byte{0x09};
  out[3] = static_cast<std::byte>(pad);
  std::memcpy(out.data() + 4, os.x.m_buffer, n);
  dds_ostreamLE_fini(&os);
}

armada_Vector seq(const std::vector<double>& v) {
  armada_Vector s{};
  armada::dds::borrow(s, std::span<const double>(v));
  return s;
}

json header_json(const armada_SampleHeader& h) {
  return {{"run_id", h.run_id}, {"sender_id", h.sender_id}, {"step", h.step}, {"t_ns", h.t_ns}};
}

struct follower_state {
  std::uint32_t id;
  std::vector<double> x, x_dot, q, q_dot, tau;
  double e_norm = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"armada_live_demo: a live server publishing synthetic armada data"};
  armada::live::server_config cfg;
  cfg.port = 0;
  double duration = 5, step = 0.001, rtf = 1;
  int followers = 2;
  bool wait_subscribed = false;
  std::string record_file, stats_file;
  app.add_option("--address", cfg.address, "listen address");
  app.add_option("--port", cfg.port, "listen port (0: any free port)");
  app.add_option("--rate", cfg.rate_hz, "the server's rate limit per client and channel [Hz] (0: none)");
  app.add_option("--duration", duration, "simulated seconds to publish")->check(CLI::PositiveNumber);
  app.add_option("--step", step, "simulated step [s]")->check(CLI::PositiveNumber);
  app.add_option("--followers", followers, "followers")->check(CLI::Range(1, 16));
  app.add_option("--realtime-factor", rtf, "simulated seconds per wall second (0: unpaced)")->check(CLI::NonNegativeNumber);
  app.add_flag("--wait-subscribed", wait_subscribed, "start publishing once every channel has a subscriber (30 s at most)");
  app.add_option("--record", record_file, "write every published CDR message (JSON lines)");
  app.add_option("--stats", stats_file, "write the server's stats (JSON) at the end");
  // For the checkers' self-test (e2e.live.self_test): what a broken server would do.
  std::int64_t corrupt = -1, drop = -1;
  app.add_option("--corrupt-message", corrupt, "flip one byte of the N-th CDR message published (recorded as it should be)");
  app.add_option("--drop-message", drop, "record but never publish the N-th CDR message");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_default_logger(spdlog::stderr_color_mt("demo"));
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  try {
    cfg.metadata["demo"] = "armada_live_demo";
    armada::live::server srv(cfg);
    const std::string idl = armada_idl_text();
    std::map<std::string, armada::live::channel_id> ch;
    auto cdr_channel = [&](const std::string& topic, const std::string& type) {
      ch[topic] = srv.add_channel(topic, "armada::" + type, idl);
    };
    cdr_channel("LeaderState", "LeaderState");
    for (int i = 1; i <= followers; ++i) {
      cdr_channel(fmt::format("EndEffectorState_{}", i), "EndEffectorState");
      cdr_channel(fmt::format("JointState_{}", i), "JointState");
      cdr_channel(fmt::format("TorqueCommand_{}", i), "TorqueCommand");
    }
    ch[std::string(armada::live::snapshot_topic)] =
        srv.add_json_channel(std::string(armada::live::snapshot_topic), std::string(armada::live::snapshot_schema_name),
                             std::string(armada::live::snapshot_json_schema()));
    srv.start();
    const std::string host = cfg.address.find(':') != std::string::npos ? "[" + cfg.address + "]" : cfg.address;
    json hello = {{"port", srv.port()},
                  {"url", fmt::format("ws://{}:{}", host, srv.port())},
                  {"page", fmt::format("http://{}:{}/", host, srv.port())},
                  {"channels", ch}};
    for (const auto& [id, spec] : srv.channels()) hello["channels"][spec.topic] = id;
    std::cout << hello.dump() << std::endl;

    if (wait_subscribed) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      auto all = [&] {
        for (const auto& [id, spec] : srv.channels())
          if (srv.subscriber_count(id) == 0) return false;
        return true;
      };
      while (!all() && !g_stop) {
        if (std::chrono::steady_clock::now() > deadline) {
          std::cerr << "armada_live_demo: --wait-subscribed: not every channel has a subscriber after 30 s\n";
          return 1;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }

    std::ofstream record;
    if (!record_file.empty()) {
      record.open(record_file);
      if (!record) throw std::runtime_error("cannot write --record file " + record_file);
    }
    std::map<std::string, std::uint64_t> published;
    std::vector<std::byte> buf;
    std::string snap_json;
    std::vector<follower_state> fs(static_cast<std::size_t>(followers));
    for (int i = 0; i < followers; ++i) {
      fs[i].id = static_cast<std::uint32_t>(i + 1);
      fs[i].x.resize(2);
      fs[i].x_dot.resize(2);
      fs[i].q.resize(3);
      fs[i].q_dot.resize(3);
      fs[i].tau.resize(3);
    }
    std::vector<double> xd(2), xd_dot(2), xd_ddot(2), v;
    std::int64_t nth = 0;  // CDR messages published so far
    auto publish = [&](const std::string& topic, std::uint64_t t_ns, const auto& sample, const json& value) {
      encode(sample, buf);
      const std::int64_t n = nth++;
      if (n == corrupt) buf[buf.size() - 5] ^= std::byte{0x5a};  // inside the last double: decodes, but wrong
      if (n != drop) srv.publish(ch.at(topic), t_ns, buf);
      ++published[topic];
      if (record) record << json{{"topic", topic}, {"log_time", t_ns}, {"value", value}}.dump() << '\n';
    };

    srv.status(armada::live::status_level::info, "demo started");
    const auto steps = static_cast<std::uint64_t>(std::llround(duration / step));
    const auto per_second = static_cast<std::uint64_t>(std::max(1ll, std::llround(1 / step)));
    const auto wall0 = std::chrono::steady_clock::now();
    for (std::uint64_t k = 0; k < steps && !g_stop; ++k) {
      const double t = static_cast<double>(k) * step;
      const auto t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
      const auto log_time = static_cast<std::uint64_t>(t_ns);
      if (rtf > 0)
        std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                  std::chrono::duration<double>(t / rtf)));
      // The leader circles (x_d = c + r (cos w t, sin w t)); follower i starts off and converges.
      const double w = 0.5, r = 0.5;
      xd = {1.5 + r * std::cos(w * t), 0.5 + r * std::sin(w * t)};
      xd_dot = {-r * w * std::sin(w * t), r * w * std::cos(w * t)};
      xd_ddot = {-r * w * w * std::cos(w * t), -r * w * w * std::sin(w * t)};
      armada_LeaderState ls{};
      ls.header = {run_id, 0, k, t_ns};
      ls.x_d = seq(xd);
      ls.xd_dot = seq(xd_dot);
      ls.xd_ddot = seq(xd_ddot);
      ls.v = seq(v);
      publish("LeaderState", log_time, ls,
              {{"header", header_json(ls.header)}, {"x_d", xd}, {"xd_dot", xd_dot}, {"xd_ddot", xd_ddot}, {"v", v}});
      if (k == 0) {  // the bytes must read back through Cyclone's own validating decoder
        armada::dds::cdr_decoder<armada_LeaderState> dec;
        armada_LeaderState back{};
        const bool ok = dec.decode(buf, back) && back.header.step == k && back.x_d._length == 2 &&
                        back.x_d._buffer[0] == xd[0] && back.xd_ddot._buffer[1] == xd_ddot[1];
        dds_sample_free(&back, &armada_LeaderState_desc, DDS_FREE_CONTENTS);
        if (!ok) throw std::runtime_error("encoded LeaderState does not decode back: " + dec.error());
      }
      std::vector<armada::live::follower_snapshot> snaps;
      for (follower_state& f : fs) {
        const double decay = std::exp(-t / (0.5 + 0.3 * f.id));
        const double a = 0.4 * f.id;
        f.x = {xd[0] + 0.3 * decay * std::cos(a + 3 * t), xd[1] + 0.3 * decay * std::sin(a + 3 * t)};
        f.x_dot = {xd_dot[0], xd_dot[1]};
        f.e_norm = std::hypot(f.x[0] - xd[0], f.x[1] - xd[1]);
        for (std::size_t j = 0; j < 3; ++j) {
          f.q[j] = std::sin(t + static_cast<double>(j + f.id));
          f.q_dot[j] = std::cos(t + static_cast<double>(j + f.id));
          f.tau[j] = 10 * decay * std::sin(5 * t + static_cast<double>(j));
        }
        const auto sid = f.id;
        armada_EndEffectorState ee{};
        ee.header = {run_id, sid, k, t_ns};
        ee.id = sid;
        ee.x = seq(f.x);
        ee.x_dot = seq(f.x_dot);
        publish(fmt::format("EndEffectorState_{}", sid), log_time, ee,
                {{"header", header_json(ee.header)}, {"id", sid}, {"x", f.x}, {"x_dot", f.x_dot}});
        armada_JointState js{};
        js.header = {run_id, sid, k, t_ns};
        js.id = sid;
        js.q = seq(f.q);
        js.q_dot = seq(f.q_dot);
        js.diverged = false;
        publish(fmt::format("JointState_{}", sid), log_time, js,
                {{"header", header_json(js.header)}, {"id", sid}, {"q", f.q}, {"q_dot", f.q_dot}, {"diverged", false}});
        armada_TorqueCommand tc{};
        tc.header = {run_id, sid, k, t_ns};
        tc.id = sid;
        tc.tau = seq(f.tau);
        tc.diverged = false;
        publish(fmt::format("TorqueCommand_{}", sid), log_time, tc,
                {{"header", header_json(tc.header)}, {"id", sid}, {"tau", f.tau}, {"diverged", false}});
        snaps.push_back({sid, f.x, f.e_norm});
      }
      armada::live::write_json({t, xd, snaps}, snap_json);
      srv.publish(ch.at(std::string(armada::live::snapshot_topic)), log_time,
                  {reinterpret_cast<const std::byte*>(snap_json.data()), snap_json.size()});
      ++published[std::string(armada::live::snapshot_topic)];
      srv.set_time(log_time);
      if (record) record.flush();  // a reader of the page compares with it while the demo goes on
      if (k > 0 && k % per_second == 0) srv.status(armada::live::status_level::info, fmt::format("t = {:.0f} s", t));
      if (k == per_second)
        srv.status(armada::live::status_level::warning, "follower-2: synthetic deadline miss at t = 1 s");
    }
    if (record) record.flush();  // complete before a client sees the last status
    srv.status(armada::live::status_level::info, "demo finished");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let clients read the last frames
    srv.stop();
    const json stats = armada::live::to_json(srv.stats());
    if (!stats_file.empty()) std::ofstream(stats_file) << stats.dump(2) << '\n';
    std::cout << json{{"published", published}, {"steps", steps}, {"stats", stats}}.dump() << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "armada_live_demo: " << e.what() << '\n';
    return 1;
  }
}
