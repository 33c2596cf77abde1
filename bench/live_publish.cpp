// armada_live_bench: the cost of live::server::publish() on the publishing thread, with no
// client, with one client that reads, and with one that never reads (its queue full), each
// as a ratio against the no-client case measured in the same run.
//
//   armada_live_bench [--calls 200000] [--rounds 5] [--payload 256]
//
// One call per 1 ms of log time (a 1 kHz run), each at the default rate limit (100 Hz: one
// call in ten is queued) and without a limit (every call queued, or dropped when full).
// Variants are interleaved round by round; min and median over the rounds are printed.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "armada/live/server.hpp"
#include "ws_client.hpp"

namespace {

using clock_type = std::chrono::steady_clock;
using armada::live::test::ws_client;

struct variant {
  std::string name;
  double rate_hz;
  enum { none, reader, stuck } client;
  std::unique_ptr<armada::live::server> srv;
  armada::live::channel_id ch = 0;
  std::unique_ptr<ws_client> peer;
  std::thread reader_thread;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> frames{0};
  std::vector<double> ns_per_call;
  std::uint64_t log_time = 0;
};

void setup(variant& v) {
  armada::live::server_config c;
  c.port = 0;
  c.rate_hz = v.rate_hz;
  c.max_queue_bytes_per_client = 1 << 20;
  v.srv = std::make_unique<armada::live::server>(c);
  v.ch = v.srv->add_channel("JointState_1", "armada::JointState", "idl");
  v.srv->start();
  if (v.client == variant::none) return;
  v.peer = std::make_unique<ws_client>(v.srv->port());
  v.peer->next_op("advertise");
  v.peer->subscribe(1, v.ch);
  for (int i = 0; i < 1000 && v.srv->subscriber_count(v.ch) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (v.srv->subscriber_count(v.ch) != 1) throw std::runtime_error(v.name + ": the client did not subscribe");
  if (v.client == variant::reader)
    v.reader_thread = std::thread([&v] {
      while (!v.stop.load())
        if (v.peer->next(std::chrono::milliseconds(50))) v.frames.fetch_add(1);
    });
}

double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"armada_live_bench: cost of live::server::publish()"};
  std::uint64_t calls = 200000;
  int rounds = 5;
  std::size_t payload_bytes = 256;
  app.add_option("--calls", calls, "publish() calls per measurement")->check(CLI::PositiveNumber);
  app.add_option("--rounds", rounds, "rounds (variants interleaved)")->check(CLI::PositiveNumber);
  app.add_option("--payload", payload_bytes, "payload bytes")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  // The library logs through "armada.live"; register it quiet (connects and disconnects).
  auto quiet = std::make_shared<spdlog::logger>("armada.live", spdlog::default_logger()->sinks().begin(),
                                                spdlog::default_logger()->sinks().end());
  quiet->set_level(spdlog::level::warn);
  spdlog::register_logger(quiet);

  std::vector<std::unique_ptr<variant>> vs;
  for (double rate : {100.0, 0.0})
    for (auto kind : {variant::none, variant::reader, variant::stuck}) {
      auto v = std::make_unique<variant>();
      v->rate_hz = rate;
      v->client = kind;
      v->name = fmt::format("{} ({})", kind == variant::none ? "no client" : kind == variant::reader ? "1 reading client" : "1 stuck client",
                            rate > 0 ? "100 Hz limit" : "no limit");
      setup(*v);
      vs.push_back(std::move(v));
    }
  const std::vector<std::byte> payload(payload_bytes, std::byte{0x5a});
  for (int r = 0; r < rounds; ++r)
    for (auto& v : vs) {
      const auto t0 = clock_type::now();
      for (std::uint64_t k = 0; k < calls; ++k) v->srv->publish(v->ch, (v->log_time += 1'000'000), payload);
      const auto t1 = clock_type::now();
      v->ns_per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(calls));
      // Let the server thread and the reader finish before the next variant is timed: both
      // compete for the same cores.
      for (int i = 0; i < 500; ++i) {
        const auto st = v->srv->stats();
        if (st.clients.empty() || v->client == variant::stuck || st.clients[0].queued_bytes == 0) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  fmt::print("live::server::publish(), {} calls x {} rounds, {} B payload, log time step 1 ms\n", calls, rounds,
             payload_bytes);
  fmt::print("{:<36} {:>12} {:>12} {:>14} {:>12} {:>12}\n", "variant", "min ns/call", "median", "ratio (median)",
             "dropped", "frames read");
  for (auto& v : vs) {
    const double base = median(vs[v->rate_hz > 0 ? 0 : 3]->ns_per_call);
    std::uint64_t dropped = 0;
    for (const auto& c : v->srv->stats().clients) dropped += c.dropped_queue_full;
    fmt::print("{:<36} {:>12.1f} {:>12.1f} {:>13.2f}x {:>12} {:>12}\n", v->name,
               *std::min_element(v->ns_per_call.begin(), v->ns_per_call.end()), median(v->ns_per_call),
               median(v->ns_per_call) / base, dropped, v->frames.load());
  }
  for (auto& v : vs) {
    v->stop.store(true);
    if (v->reader_thread.joinable()) v->reader_thread.join();
    v->srv->stop();
  }
  return 0;
}
