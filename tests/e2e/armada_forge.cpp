// Test tool: forges DDS traffic into a live run on 127.0.0.1, to show what a lockstep run
// does when its transport is tampered with. Modes:
//   heartbeat     RTPS HEARTBEATs in the name of the run's writers (their GUIDs, learnt
//                 from DDS discovery) claiming that every sample up to a huge sequence
//                 number is gone: reliable readers skip ahead and drop the real samples.
//   garbage       random datagrams;
//   rtps-garbage  "RTPS" headers followed by random bytes.
// Every datagram goes to 127.0.0.1, to the unicast ports of participant indices 0..60 of
// the run's domain (7400 + 250 d + 10 + 2 i and + 11 + 2 i), for --seconds.
//   armada_forge --domain D --partition P --mode MODE [--seconds S] [--topics PREFIX,...]
#include <CLI/CLI.hpp>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "armada/dds/dds.hpp"
#include "armada/services/context.hpp"

namespace {

struct writer_guid {
  std::array<unsigned char, 16> guid;
  std::string topic;
};

bool in_partition(const dds_qos_t* q, const std::string& partition) {
  uint32_t n = 0;
  char** ps = nullptr;
  if (!q || !dds_qget_partition(q, &n, &ps)) return false;
  bool found = false;
  for (uint32_t i = 0; i < n; ++i) {
    found = found || partition == ps[i];
    dds_free(ps[i]);
  }
  dds_free(ps);
  return found;
}

/// The run's writers of topics starting with one of `prefixes`, from discovery.
std::vector<writer_guid> discover(dds_entity_t pp, const std::string& partition, const std::vector<std::string>& prefixes) {
  const dds_entity_t rd = dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  std::vector<writer_guid> found;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < until) {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const int n = dds_take(rd, samples, infos, 64, 64);
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      const std::string topic = e->topic_name;
      bool wanted = false;
      for (const auto& p : prefixes) wanted = wanted || topic.rfind(p, 0) == 0;
      if (!wanted || !in_partition(e->qos, partition)) continue;
      writer_guid w;
      std::memcpy(w.guid.data(), e->key.v, 16);
      w.topic = topic;
      found.push_back(w);
    }
    if (n > 0) dds_return_loan(rd, samples, n);
    if (!found.empty() && n == 0) break;  // discovery has settled
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return found;
}

/// An RTPS message with one HEARTBEAT from writer `w` (its participant's prefix in the
/// header): samples firstSN..lastSN are available, so everything before firstSN is gone.
std::vector<unsigned char> heartbeat(const writer_guid& w, std::int32_t count) {
  std::vector<unsigned char> m = {'R', 'T', 'P', 'S', 2, 1, 0x01, 0x10};
  m.insert(m.end(), w.guid.begin(), w.guid.begin() + 12);
  m.insert(m.end(), {0x07, 0x01 | 0x02, 28, 0});   // HEARTBEAT, little endian + final, 28 bytes
  m.insert(m.end(), {0, 0, 0, 0});                   // readerId: unknown (every reader)
  m.insert(m.end(), w.guid.begin() + 12, w.guid.end());  // writerId
  auto put32 = [&](std::uint32_t v) {
    for (int b = 0; b < 4; ++b) m.push_back(static_cast<unsigned char>(v >> (8 * b)));
  };
  put32(0x40000000u);  // firstSN.high: far ahead of the run's samples
  put32(1);            // firstSN.low
  put32(0x40000000u);  // lastSN.high
  put32(1);            // lastSN.low
  put32(static_cast<std::uint32_t>(count));
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"forge DDS traffic into a run on 127.0.0.1"};
  int domain = 0;
  double seconds = 5;
  std::string partition, mode, topics = "JointState_,EndEffectorState_,TorqueCommand_,LeaderState";
  app.add_option("--domain", domain)->required()->check(CLI::Range(0, 232));
  app.add_option("--partition", partition)->required();
  app.add_option("--mode", mode)->required()->check(CLI::IsMember({"heartbeat", "garbage", "rtps-garbage"}));
  app.add_option("--seconds", seconds)->check(CLI::Range(0.1, 60.0));
  app.add_option("--topics", topics, "Comma-separated topic prefixes whose writers heartbeat mode impersonates");
  CLI11_PARSE(app, argc, argv);

  std::vector<writer_guid> writers;
  if (mode == "heartbeat") {
    armada::svc::service_options o;
    o.domain = domain;
    armada::dds::domain d(domain, armada::svc::dds_config_of(o));
    armada::dds::participant pp(d);
    std::vector<std::string> prefixes;
    std::stringstream ss(topics);
    for (std::string t; std::getline(ss, t, ',');) prefixes.push_back(t);
    writers = discover(pp.get(), partition, prefixes);
    if (writers.empty()) {
      std::fprintf(stderr, "armada_forge: no writers of the run found in partition %s\n", partition.c_str());
      return 1;
    }
  }
  const int sock = socket(AF_INET, SOCK_DGRAM, 0);
  if (sock < 0) return 1;
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::mt19937_64 rng(1);  // seeded: the same garbage every time
  std::uniform_int_distribution<int> byte(0, 255), len(16, 400);
  std::uint64_t sent = 0;
  std::int32_t count = 1 << 20;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    std::vector<std::vector<unsigned char>> msgs;
    if (mode == "heartbeat") {
      for (const writer_guid& w : writers) msgs.push_back(heartbeat(w, ++count));
    } else {
      for (int k = 0; k < 8; ++k) {
        std::vector<unsigned char> m(static_cast<std::size_t>(len(rng)));
        for (auto& b : m) b = static_cast<unsigned char>(byte(rng));
        if (mode == "rtps-garbage") std::memcpy(m.data(), "RTPS\x02\x01\x01\x10", 8);
        msgs.push_back(std::move(m));
      }
    }
    for (int i = 0; i <= 60; ++i)
      for (int off : {10, 11}) {
        to.sin_port = htons(static_cast<std::uint16_t>(7400 + 250 * domain + off + 2 * i));
        for (const auto& m : msgs)
          if (sendto(sock, m.data(), m.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) > 0) ++sent;
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  close(sock);
  std::printf("armada_forge: %s: %zu writers impersonated, %llu datagrams sent\n", mode.c_str(), writers.size(),
              static_cast<unsigned long long>(sent));
  return 0;
}
