// Seed corpora of the MCAP and CDR fuzz targets, from a recorded run.
//
//   armada_fuzz_corpus reduce RUN.mcap OUT.mcap      a small MCAP of the recording: up to 4
//       messages per channel, schema texts cut to 64 bytes, no attachments (how
//       corpus/run-tiny.mcap was made from `armada run tests/scenarios/good-minimal.yaml
//       --duration 0.02`)
//   armada_fuzz_corpus seeds RUN.mcap MCAP_DIR CDR_DIR
//       MCAP_DIR: RUN.mcap rewritten uncompressed, with zstd and with lz4, in chunks of
//       256 bytes and of 1 MB, and cut short in the middle of a chunk; CDR_DIR: one file
//       per recorded message, its first byte the type's index in cdr_fuzz.cpp.
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "armada/record/mcap.hpp"

namespace rec = armada::record;

namespace {

const char* const type_order[] = {"LeaderState",           "EndEffectorState", "JointState", "TorqueCommand", "NeighbourList",
                                  "ControllerDiagnostics", "ServiceEvent",     "LoopTiming", "LinkStats",     "LinkFaultLog"};

struct message {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  std::vector<std::byte> data;
};

struct recording {
  std::map<std::uint16_t, rec::schema_info> schemas;
  std::map<std::uint16_t, rec::channel_info> channels;
  std::vector<message> messages;
};

recording read_all(const std::string& path, std::size_t per_channel) {
  rec::mcap_reader r(path);
  recording out;
  std::map<std::uint16_t, std::size_t> seen;
  r.for_each_message([&](const rec::message_view& m) {
    if (seen[m.channel->id]++ >= per_channel) return;
    out.messages.push_back({m.channel->id, m.sequence, m.log_time, m.publish_time, {m.data.begin(), m.data.end()}});
  });
  out.schemas = r.schemas();
  out.channels = r.channels();
  return out;
}

void write(const recording& in, const std::string& path, rec::writer_options o, std::size_t schema_bytes) {
  rec::mcap_writer w(path, o);
  std::map<std::uint16_t, std::uint16_t> schema_id, channel_id;
  for (const auto& [id, s] : in.schemas) schema_id[id] = w.add_schema(s.name, s.encoding, std::string_view(s.data).substr(0, schema_bytes));
  for (const auto& [id, c] : in.channels) channel_id[id] = w.add_channel(c.schema_id ? schema_id.at(c.schema_id) : 0, c.topic, c.message_encoding, c.metadata);
  for (const message& m : in.messages) w.write(channel_id.at(m.channel), m.sequence, m.log_time, m.publish_time, m.data);
  w.metadata("seed", {{"made_by", "armada_fuzz_corpus"}});
  w.close();
}

int type_index(const std::string& schema_name) {
  for (int i = 0; i < 10; ++i)
    if (schema_name == std::string("armada::") + type_order[i]) return i;
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "reduce" && argc == 4) {
      write(read_all(argv[2], 4), argv[3], {rec::compression::zstd, 4096, std::chrono::milliseconds(250), "", "armada"}, 64);
      return 0;
    }
    if (mode == "seeds" && argc == 5) {
      const recording all = read_all(argv[2], 1000000);
      const std::filesystem::path mdir = argv[3], cdir = argv[4];
      std::filesystem::create_directories(mdir);
      std::filesystem::create_directories(cdir);
      int k = 0;
      for (auto c : {rec::compression::none, rec::compression::zstd, rec::compression::lz4})
        for (std::size_t chunk : {std::size_t{256}, std::size_t{1} << 20})
          write(all, (mdir / ("seed-" + std::to_string(k++) + ".mcap")).string(), {c, chunk, std::chrono::milliseconds(250), "", "armada"},
                1 << 20);
      {
        // A file cut short inside a chunk (what a killed logger leaves).
        const auto full = mdir / "seed-0.mcap";
        std::ifstream in(full, std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), {});
        std::ofstream(mdir / "seed-cut.mcap", std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 2 / 3));
      }
      int n = 0;
      for (const message& m : all.messages) {
        const auto& ch = all.channels.at(m.channel);
        const int t = type_index(ch.schema_id ? all.schemas.at(ch.schema_id).name : "");
        if (t < 0) continue;
        std::ofstream f(cdir / (std::string(type_order[t]) + "-" + std::to_string(n++)), std::ios::binary);
        const char type = static_cast<char>(t);
        f.write(&type, 1);
        f.write(reinterpret_cast<const char*>(m.data.data()), static_cast<std::streamsize>(m.data.size()));
      }
      std::printf("armada_fuzz_corpus: %d MCAP seeds in %s, %d CDR samples in %s\n", k + 1, mdir.c_str(), n, cdir.c_str());
      return 0;
    }
    std::fprintf(stderr, "usage: %s reduce RUN.mcap OUT.mcap | seeds RUN.mcap MCAP_DIR CDR_DIR\n", argv[0]);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armada_fuzz_corpus: %s\n", e.what());
    return 1;
  }
}
