// Tests of the MCAP writer and reader. The file layout is checked by a small parser of this
// file's own (and its own bitwise CRC-32), independent of the library's decoding code.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <cstdio>
#include <iterator>
#include <map>
#include <optional>
#include <random>
#include <thread>

#include "alloc_counter.hpp"
#include "armada/record/mcap.hpp"

namespace fs = std::filesystem;
using namespace armada::record;
using bytes = std::vector<std::byte>;

namespace {

// ---- test utilities ----------------------------------------------------------------------

/// A fresh directory under the system temp dir, removed with everything in it.
class temp_dir {
public:
  temp_dir() {
    static int counter = 0;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("armada_record_") + info->name() + "_" + std::to_string(::getpid()) + "_" +
                       std::to_string(counter++);
    std::replace(name.begin(), name.end(), '/', '_');
    path_ = fs::temp_directory_path() / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~temp_dir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  temp_dir(const temp_dir&) = delete;
  temp_dir& operator=(const temp_dir&) = delete;
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
  fs::path path_;
};

bytes read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  bytes b(chars.size());
  std::memcpy(b.data(), chars.data(), chars.size());
  return b;
}

void write_file(const std::string& path, std::span<const std::byte> b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// CRC-32 (ISO-HDLC), bit by bit: deliberately not the library's table-driven one.
std::uint32_t bitwise_crc32(std::span<const std::byte> data) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (const std::byte b : data) {
    c ^= static_cast<std::uint32_t>(b);
    for (int k = 0; k < 8; ++k)
      c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

std::span<const std::byte> as_span(std::string_view s) { return std::as_bytes(std::span<const char>(s.data(), s.size())); }
std::string as_text(std::span<const std::byte> b) { return {reinterpret_cast<const char*>(b.data()), b.size()}; }

/// Little-endian field reader over a byte range; fails the test (by throwing) on overrun.
struct field_reader {
  std::span<const std::byte> b;
  std::size_t pos = 0;

  std::uint64_t uint(std::size_t n) {
    if (pos + n > b.size())
      throw std::runtime_error("test parser: field overrun");
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(b[pos + i]) << (8 * i);
    pos += n;
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(uint(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(uint(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(uint(4)); }
  std::uint64_t u64() { return uint(8); }
  std::span<const std::byte> raw(std::uint64_t n) {
    if (pos + n > b.size())
      throw std::runtime_error("test parser: field overrun");
    auto s = b.subspan(pos, static_cast<std::size_t>(n));
    pos += static_cast<std::size_t>(n);
    return s;
  }
  std::string str() { return as_text(raw(u32())); }
  [[nodiscard]] bool done() const { return pos == b.size(); }
};

constexpr std::string_view mcap_magic{"\x89MCAP0\r\n", 8};

/// One record of a file: opcode, where it starts (at the opcode), its content.
struct raw_record {
  std::uint8_t op = 0;
  std::uint64_t offset = 0;
  std::span<const std::byte> content;
  [[nodiscard]] std::uint64_t end() const { return offset + 9 + content.size(); }
};

/// The records from `from` on, as far as they are complete.
std::vector<raw_record> records_of(std::span<const std::byte> file, std::uint64_t from) {
  std::vector<raw_record> out;
  std::uint64_t at = from;
  while (at + 9 <= file.size()) {
    field_reader r{file.subspan(static_cast<std::size_t>(at), 9)};
    raw_record rec;
    rec.op = r.u8();
    const std::uint64_t len = r.u64();
    if (len > file.size() - at - 9)
      break;
    rec.offset = at;
    rec.content = file.subspan(static_cast<std::size_t>(at + 9), static_cast<std::size_t>(len));
    out.push_back(rec);
    at = rec.end();
    if (rec.op == 0x02)  // Footer
      break;
  }
  return out;
}

/// A Chunk record as found in the data section, with what its MessageIndex records say.
struct chunk_seen {
  std::uint64_t offset = 0, end = 0;           ///< the Chunk record
  std::uint64_t start_time = 0, end_time = 0, uncompressed_size = 0;
  std::uint32_t crc = 0;
  std::string compression;
  std::span<const std::byte> records;          ///< as stored (maybe compressed)
  std::map<std::uint16_t, std::uint64_t> index_offsets;  ///< channel -> MessageIndex record offset
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;  ///< channel -> entries
  std::uint64_t index_end = 0;                 ///< end of the last MessageIndex after the chunk
  std::uint64_t messages = 0;                  ///< entries in the MessageIndex records
};

std::vector<chunk_seen> chunks_of(std::span<const std::byte> file) {
  std::vector<chunk_seen> chunks;
  for (const raw_record& rec : records_of(file, 8)) {
    if (rec.op == 0x06) {
      field_reader r{rec.content};
      chunk_seen c;
      c.offset = rec.offset;
      c.end = c.index_end = rec.end();
      c.start_time = r.u64();
      c.end_time = r.u64();
      c.uncompressed_size = r.u64();
      c.crc = r.u32();
      c.compression = r.str();
      c.records = r.raw(r.u64());
      EXPECT_TRUE(r.done());
      chunks.push_back(c);
    } else if (rec.op == 0x07 && !chunks.empty() && chunks.back().index_end == rec.offset) {
      field_reader r{rec.content};
      chunk_seen& c = chunks.back();
      const std::uint16_t channel = r.u16();
      field_reader entries{r.raw(r.u32())};
      EXPECT_TRUE(r.done());
      EXPECT_EQ(c.index_offsets.count(channel), 0u) << "two MessageIndex records for one channel";
      c.index_offsets[channel] = rec.offset;
      while (!entries.done()) {
        const std::uint64_t t = entries.u64();
        c.index[channel].emplace_back(t, entries.u64());
        ++c.messages;
      }
      c.index_end = rec.end();
    }
  }
  return chunks;
}

// ---- a sample recording -------------------------------------------------------------------

struct expected_message {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  bytes data;
};

struct sample {
  std::vector<expected_message> messages;
  std::vector<std::pair<std::string, std::string>> attachments;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
};

const std::map<std::string, std::string> channel1_metadata{{"qos", "reliable"}, {"rate_hz", "1000"}};

/// Two schemas; three channels (one without schema); `n` messages whose log times go back
/// and forth between channels; two attachments and two Metadata records along the way.
sample fill(mcap_writer& w, int n, unsigned seed, std::size_t max_payload = 200) {
  sample s;
  const auto s1 = w.add_schema("armada/State", "ros2msg", "float64 x\nfloat64 v\n");
  const auto s2 = w.add_schema("armada/Cmd", "omgidl", "struct Cmd { double u; };");
  const auto c1 = w.add_channel(s1, "/arm/state", "cdr", channel1_metadata);
  const auto c2 = w.add_channel(s2, "/arm/cmd", "cdr");
  const auto c3 = w.add_channel(0, "/log", "json");
  const std::uint16_t ids[] = {c1, c2, c3};
  std::mt19937 rng(seed);
  for (int i = 0; i < n; ++i) {
    expected_message m;
    m.channel = ids[rng() % 3];
    m.sequence = static_cast<std::uint32_t>(i);
    // Simulated time: channel 2 lags 3 ms behind, so log times go backwards between channels.
    m.log_time = 1'000'000'000ull + static_cast<std::uint64_t>(i) * 1000u + rng() % 500u -
                 (m.channel == c2 ? 3'000'000u : 0u);
    m.publish_time = m.log_time + 7;
    m.data.resize(rng() % (max_payload + 1));
    for (std::size_t k = 0; k < m.data.size(); ++k)
      m.data[k] = static_cast<std::byte>((static_cast<std::size_t>(i) * 31u + k) & 0xFFu);
    w.write(m.channel, m.sequence, m.log_time, m.publish_time, m.data);
    s.messages.push_back(std::move(m));
    if (i == n / 3) {
      const std::string yaml = "gains: [1, 2, 3]\n";
      w.attach("params.yaml", "text/yaml", 5, 6, as_span(yaml));
      s.attachments.emplace_back("params.yaml", yaml);
      w.metadata("run", {{"seed", std::to_string(seed)}, {"scenario", "two_arms"}});
      s.metadata.emplace_back("run", std::map<std::string, std::string>{{"seed", std::to_string(seed)},
                                                                        {"scenario", "two_arms"}});
    }
    if (i == 2 * n / 3) {
      w.attach("empty.bin", "application/octet-stream", 0, 0, {});
      s.attachments.emplace_back("empty.bin", "");
      w.metadata("empty", {});
      s.metadata.emplace_back("empty", std::map<std::string, std::string>{});
    }
  }
  return s;
}

std::vector<expected_message> read_all(mcap_reader& r, read_result* result = nullptr) {
  std::vector<expected_message> got;
  const read_result res = r.for_each_message([&](const message_view& m) {
    got.push_back({m.channel->id, m.sequence, m.log_time, m.publish_time, bytes(m.data.begin(), m.data.end())});
  });
  EXPECT_EQ(res.messages, got.size());
  if (result != nullptr)
    *result = res;
  return got;
}

void expect_same_messages(const std::vector<expected_message>& got, const std::vector<expected_message>& want,
                          std::size_t count) {
  ASSERT_EQ(got.size(), count);
  for (std::size_t i = 0; i < count; ++i) {
    EXPECT_EQ(got[i].channel, want[i].channel) << i;
    EXPECT_EQ(got[i].sequence, want[i].sequence) << i;
    EXPECT_EQ(got[i].log_time, want[i].log_time) << i;
    EXPECT_EQ(got[i].publish_time, want[i].publish_time) << i;
    EXPECT_EQ(got[i].data, want[i].data) << i;
  }
}

std::string name_of(compression c) {
  switch (c) {
    case compression::none: return "none";
    case compression::zstd: return "zstd";
    case compression::lz4: return "lz4";
  }
  return "?";
}

class by_compression : public ::testing::TestWithParam<compression> {};

// ---- CRC-32 -------------------------------------------------------------------------------

TEST(Crc32, MatchesTheStandardCheckValue) {
  EXPECT_EQ(bitwise_crc32(as_span("123456789")), 0xCBF43926u);
  EXPECT_EQ(armada::record::detail::crc32(as_span("123456789")), 0xCBF43926u);
  EXPECT_EQ(armada::record::detail::crc32({}), 0u);
  // Chaining gives the CRC of the concatenation.
  const std::uint32_t head = armada::record::detail::crc32(as_span("1234"));
  EXPECT_EQ(armada::record::detail::crc32_update(head, as_span("56789")), 0xCBF43926u);
}

// ---- round trip ---------------------------------------------------------------------------

TEST_P(by_compression, RoundTripsEverything) {
  temp_dir dir;
  const std::string path = dir.file("round.mcap");
  writer_options o;
  o.chunk_compression = GetParam();
  o.chunk_size = 4096;
  o.profile = "x-armada";
  sample s;
  {
    mcap_writer w(path, o);
    s = fill(w, 1000, 42);
    EXPECT_EQ(w.message_count(), 1000u);
    w.close();
    w.close();  // idempotent
  }

  mcap_reader r(path);
  EXPECT_EQ(r.profile(), "x-armada");
  EXPECT_EQ(r.library(), "armada");
  read_result res;
  const auto got = read_all(r, &res);
  EXPECT_TRUE(res.complete);
  EXPECT_EQ(res.stopped_because, "");
  expect_same_messages(got, s.messages, s.messages.size());

  ASSERT_EQ(r.schemas().size(), 2u);
  EXPECT_EQ(r.schemas().at(1).name, "armada/State");
  EXPECT_EQ(r.schemas().at(1).encoding, "ros2msg");
  EXPECT_EQ(r.schemas().at(1).data, "float64 x\nfloat64 v\n");
  EXPECT_EQ(r.schemas().at(2).name, "armada/Cmd");
  EXPECT_EQ(r.schemas().at(2).encoding, "omgidl");
  ASSERT_EQ(r.channels().size(), 3u);
  EXPECT_EQ(r.channels().at(1).topic, "/arm/state");
  EXPECT_EQ(r.channels().at(1).schema_id, 1);
  EXPECT_EQ(r.channels().at(1).message_encoding, "cdr");
  EXPECT_EQ(r.channels().at(1).metadata, channel1_metadata);
  EXPECT_EQ(r.channels().at(2).schema_id, 2);
  EXPECT_EQ(r.channels().at(3).schema_id, 0);
  EXPECT_EQ(r.channels().at(3).topic, "/log");
  EXPECT_EQ(r.attachments(), s.attachments);
  EXPECT_EQ(r.metadata(), s.metadata);

  // A second pass gives the same.
  const auto again = read_all(r);
  EXPECT_EQ(again.size(), got.size());
  EXPECT_EQ(r.attachments().size(), 2u);
}

TEST_P(by_compression, EmptyFileIsValid) {
  temp_dir dir;
  const std::string path = dir.file("empty.mcap");
  {
    writer_options o;
    o.chunk_compression = GetParam();
    mcap_writer w(path, o);
  }  // the destructor closes
  mcap_reader r(path);
  read_result res;
  EXPECT_TRUE(read_all(r, &res).empty());
  EXPECT_TRUE(res.complete);
  EXPECT_TRUE(r.channels().empty());
}

// ---- file layout, checked byte by byte ----------------------------------------------------

TEST_P(by_compression, LayoutFollowsTheSpec) {
  temp_dir dir;
  const std::string path = dir.file("layout.mcap");
  writer_options o;
  o.chunk_compression = GetParam();
  o.chunk_size = 3000;
  sample s;
  {
    mcap_writer w(path, o);
    s = fill(w, 600, 7);
  }
  const bytes file = read_file(path);
  const std::span<const std::byte> f(file);
  ASSERT_GT(file.size(), 16u + 9 + 20);
  EXPECT_EQ(as_text(f.first(8)), mcap_magic);
  EXPECT_EQ(as_text(f.last(8)), mcap_magic);

  // The records tile the file exactly: Header first, Footer last.
  const auto recs = records_of(f, 8);
  ASSERT_FALSE(recs.empty());
  EXPECT_EQ(recs.front().op, 0x01);
  EXPECT_EQ(recs.back().op, 0x02);
  EXPECT_EQ(recs.back().end() + 8, file.size());
  {
    field_reader h{recs.front().content};
    EXPECT_EQ(h.str(), "");
    EXPECT_EQ(h.str(), "armada");
    EXPECT_TRUE(h.done());
  }

  // Footer.
  const raw_record& footer = recs.back();
  ASSERT_EQ(footer.content.size(), 20u);
  field_reader fr{footer.content};
  const std::uint64_t summary_start = fr.u64();
  const std::uint64_t summary_offset_start = fr.u64();
  const std::uint32_t summary_crc = fr.u32();
  const auto crc_span = f.subspan(static_cast<std::size_t>(summary_start),
                                  static_cast<std::size_t>(footer.offset + 1 + 8 + 16 - summary_start));
  EXPECT_EQ(summary_crc, bitwise_crc32(crc_span));

  std::map<std::uint64_t, const raw_record*> at;  // record start -> record
  for (const auto& rec : recs)
    at[rec.offset] = &rec;
  ASSERT_TRUE(at.count(summary_start)) << "summary_start is not at a record";
  ASSERT_TRUE(at.count(summary_offset_start)) << "summary_offset_start is not at a record";
  EXPECT_EQ(at.at(summary_offset_start)->op, 0x0E);

  // The data section ends with DataEnd, just before summary_start.
  std::size_t i_data_end = 0;
  while (i_data_end < recs.size() && recs[i_data_end].op != 0x0F)
    ++i_data_end;
  ASSERT_LT(i_data_end, recs.size());
  EXPECT_EQ(recs[i_data_end].end(), summary_start);
  EXPECT_EQ(recs[i_data_end].content.size(), 4u);
  for (std::size_t i = 1; i < i_data_end; ++i) {
    const std::uint8_t op = recs[i].op;
    EXPECT_TRUE(op == 0x03 || op == 0x04 || op == 0x06 || op == 0x07 || op == 0x09 || op == 0x0C)
        << "opcode " << int{op} << " in the data section";
  }

  // Summary: grouped by opcode; Statistics after the Channels; then the SummaryOffsets.
  std::vector<const raw_record*> summary, offsets;
  for (const auto& rec : recs) {
    if (rec.offset >= summary_start && rec.offset < summary_offset_start)
      summary.push_back(&rec);
    else if (rec.offset >= summary_offset_start && rec.op != 0x02)
      offsets.push_back(&rec);
  }
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups;  // op -> (start, end)
  for (const raw_record* rec : summary) {
    auto [it, fresh] = groups.try_emplace(rec->op, rec->offset, rec->end());
    if (!fresh) {
      EXPECT_EQ(it->second.second, rec->offset) << "summary records of opcode " << int{rec->op} << " not grouped";
      it->second.second = rec->end();
    }
  }
  for (const auto& [op, range] : groups)
    EXPECT_TRUE(op == 0x03 || op == 0x04 || op == 0x08 || op == 0x0A || op == 0x0B || op == 0x0D) << int{op};
  EXPECT_LT(groups.at(0x04).first, groups.at(0x0B).first);
  ASSERT_EQ(offsets.size(), groups.size());
  for (const raw_record* rec : offsets) {
    EXPECT_EQ(rec->op, 0x0E);
    field_reader r{rec->content};
    const std::uint8_t op = r.u8();
    const std::uint64_t start = r.u64(), length = r.u64();
    ASSERT_TRUE(groups.count(op)) << int{op};
    EXPECT_EQ(start, groups.at(op).first);
    EXPECT_EQ(length, groups.at(op).second - groups.at(op).first);
  }

  // Schema and Channel records in the summary repeat those of the data section.
  for (const raw_record* rec : summary) {
    if (rec->op != 0x03 && rec->op != 0x04)
      continue;
    bool found = false;
    for (std::size_t i = 1; i < i_data_end; ++i)
      found = found || (recs[i].op == rec->op && std::ranges::equal(recs[i].content, rec->content));
    EXPECT_TRUE(found);
  }
  {
    field_reader c{at.at(groups.at(0x04).first)->content};
    EXPECT_EQ(c.u16(), 1);  // id
    EXPECT_EQ(c.u16(), 1);  // schema id
    EXPECT_EQ(c.str(), "/arm/state");
    EXPECT_EQ(c.str(), "cdr");
    field_reader m{c.raw(c.u32())};
    std::map<std::string, std::string> md;
    while (!m.done()) {
      std::string k = m.str();
      md[k] = m.str();
    }
    EXPECT_EQ(md, channel1_metadata);
    EXPECT_TRUE(c.done());
  }

  // Chunks, as seen in the data section.
  const auto chunks = chunks_of(f);
  ASSERT_GT(chunks.size(), 3u);
  std::uint64_t messages_in_chunks = 0;
  for (const chunk_seen& c : chunks) {
    messages_in_chunks += c.messages;
    EXPECT_EQ(c.compression, name_of(GetParam()) == "none" ? "" : name_of(GetParam()));
    bytes plain;
    if (c.compression.empty()) {
      plain.assign(c.records.begin(), c.records.end());
    } else {
      // The stored bytes start with the zstd frame magic or the LZ4 *frame* magic.
      field_reader m{c.records};
      EXPECT_EQ(m.u32(), c.compression == "zstd" ? 0xFD2FB528u : 0x184D2204u);
      armada::record::detail::decompress(c.compression, c.records, c.uncompressed_size, plain);
    }
    ASSERT_EQ(plain.size(), c.uncompressed_size);
    EXPECT_EQ(c.crc, bitwise_crc32(plain));
    // Every MessageIndex entry points at a Message of its channel with that log time, the
    // entries are in log-time order, and the chunk's times bound them.
    std::uint64_t lo = UINT64_MAX, hi = 0;
    for (const auto& [channel, entries] : c.index) {
      EXPECT_TRUE(std::is_sorted(entries.begin(), entries.end()));
      for (const auto& [t, off] : entries) {
        field_reader m{std::span<const std::byte>(plain).subspan(static_cast<std::size_t>(off))};
        EXPECT_EQ(m.u8(), 0x05);
        m.u64();
        EXPECT_EQ(m.u16(), channel);
        m.u32();
        EXPECT_EQ(m.u64(), t);
        lo = std::min(lo, t);
        hi = std::max(hi, t);
      }
    }
    EXPECT_EQ(c.start_time, lo);
    EXPECT_EQ(c.end_time, hi);
  }
  EXPECT_EQ(messages_in_chunks, s.messages.size());

  // ChunkIndex records point at the Chunk records and their MessageIndex records.
  std::vector<const raw_record*> chunk_indexes;
  for (const raw_record* rec : summary)
    if (rec->op == 0x08)
      chunk_indexes.push_back(rec);
  ASSERT_EQ(chunk_indexes.size(), chunks.size());
  for (std::size_t k = 0; k < chunks.size(); ++k) {
    const chunk_seen& c = chunks[k];
    field_reader r{chunk_indexes[k]->content};
    EXPECT_EQ(r.u64(), c.start_time);
    EXPECT_EQ(r.u64(), c.end_time);
    const std::uint64_t chunk_offset = r.u64();
    ASSERT_TRUE(at.count(chunk_offset));
    EXPECT_EQ(at.at(chunk_offset)->op, 0x06);
    EXPECT_EQ(chunk_offset, c.offset);
    EXPECT_EQ(r.u64(), c.end - c.offset);  // chunk_length, with opcode and length prefix
    field_reader mio{r.raw(r.u32())};
    std::map<std::uint16_t, std::uint64_t> offsets_map;
    while (!mio.done()) {
      const std::uint16_t ch = mio.u16();
      offsets_map[ch] = mio.u64();
    }
    EXPECT_EQ(offsets_map, c.index_offsets);
    for (const auto& [ch, off] : offsets_map) {
      ASSERT_TRUE(at.count(off));
      EXPECT_EQ(at.at(off)->op, 0x07);
    }
    EXPECT_EQ(r.u64(), c.index_end - c.end);  // message_index_length
    EXPECT_EQ(r.str(), c.compression);
    EXPECT_EQ(r.u64(), c.records.size());
    EXPECT_EQ(r.u64(), c.uncompressed_size);
    EXPECT_TRUE(r.done());
  }

  // Statistics.
  {
    field_reader r{at.at(groups.at(0x0B).first)->content};
    EXPECT_EQ(r.u64(), s.messages.size());
    EXPECT_EQ(r.u16(), 2);  // schemas
    EXPECT_EQ(r.u32(), 3u);  // channels
    EXPECT_EQ(r.u32(), 2u);  // attachments
    EXPECT_EQ(r.u32(), 2u);  // metadata
    EXPECT_EQ(r.u32(), chunks.size());
    std::uint64_t lo = UINT64_MAX, hi = 0;
    std::map<std::uint16_t, std::uint64_t> per_channel;
    for (const auto& m : s.messages) {
      lo = std::min(lo, m.log_time);
      hi = std::max(hi, m.log_time);
      ++per_channel[m.channel];
    }
    EXPECT_EQ(r.u64(), lo);
    EXPECT_EQ(r.u64(), hi);
    field_reader counts{r.raw(r.u32())};
    std::map<std::uint16_t, std::uint64_t> got;
    while (!counts.done()) {
      const std::uint16_t ch = counts.u16();
      got[ch] = counts.u64();
    }
    EXPECT_EQ(got, per_channel);
    EXPECT_TRUE(r.done());
  }

  // AttachmentIndex -> Attachment records with a correct CRC; MetadataIndex -> Metadata.
  std::size_t attachments = 0, metadata = 0;
  for (const raw_record* rec : summary) {
    if (rec->op == 0x0A) {
      field_reader r{rec->content};
      const std::uint64_t off = r.u64(), len = r.u64(), log_time = r.u64(), create_time = r.u64(),
                          size = r.u64();
      const std::string name = r.str(), media_type = r.str();
      EXPECT_TRUE(r.done());
      ASSERT_TRUE(at.count(off));
      const raw_record& a = *at.at(off);
      EXPECT_EQ(a.op, 0x09);
      EXPECT_EQ(a.end() - a.offset, len);
      field_reader ar{a.content};
      EXPECT_EQ(ar.u64(), log_time);
      EXPECT_EQ(ar.u64(), create_time);
      EXPECT_EQ(ar.str(), name);
      EXPECT_EQ(ar.str(), media_type);
      const auto data = ar.raw(ar.u64());
      EXPECT_EQ(data.size(), size);
      const std::size_t covered = ar.pos;
      EXPECT_EQ(ar.u32(), bitwise_crc32(a.content.first(covered)));
      EXPECT_TRUE(ar.done());
      EXPECT_EQ(name, s.attachments[attachments].first);
      EXPECT_EQ(as_text(data), s.attachments[attachments].second);
      ++attachments;
    } else if (rec->op == 0x0D) {
      field_reader r{rec->content};
      const std::uint64_t off = r.u64(), len = r.u64();
      const std::string name = r.str();
      ASSERT_TRUE(at.count(off));
      EXPECT_EQ(at.at(off)->op, 0x0C);
      EXPECT_EQ(at.at(off)->end() - off, len);
      field_reader mr{at.at(off)->content};
      EXPECT_EQ(mr.str(), name);
      EXPECT_EQ(name, s.metadata[metadata].first);
      ++metadata;
    }
  }
  EXPECT_EQ(attachments, 2u);
  EXPECT_EQ(metadata, 2u);
}

INSTANTIATE_TEST_SUITE_P(all, by_compression,
                         ::testing::Values(compression::none, compression::zstd, compression::lz4),
                         [](const auto& p) { return name_of(p.param); });

// ---- chunking -----------------------------------------------------------------------------

TEST(McapWriter, ClosesChunksBySize) {
  temp_dir dir;
  const std::string path = dir.file("size.mcap");
  writer_options o;
  o.chunk_size = 1000;
  o.chunk_interval = std::chrono::hours(1);
  const bytes payload(100, std::byte{0x5A});
  constexpr std::uint64_t record_size = 9 + 22 + 100;
  {
    mcap_writer w(path, o);
    const auto ch = w.add_channel(0, "/t", "x-raw");
    for (std::uint32_t i = 0; i < 50; ++i)
      w.write(ch, i, i, i, payload);
  }
  const bytes file = read_file(path);
  const auto chunks = chunks_of(file);
  // 8 records of 131 bytes reach 1000: chunks of 8 messages, the last one of 2.
  ASSERT_EQ(chunks.size(), 7u);
  for (std::size_t k = 0; k + 1 < chunks.size(); ++k) {
    EXPECT_EQ(chunks[k].messages, 8u);
    EXPECT_GE(chunks[k].uncompressed_size, o.chunk_size);
    EXPECT_LT(chunks[k].uncompressed_size - record_size, o.chunk_size);
  }
  EXPECT_EQ(chunks.back().messages, 2u);
}

TEST(McapWriter, ClosesChunksByInterval) {
  using namespace std::chrono_literals;
  temp_dir dir;
  const std::string path = dir.file("interval.mcap");
  writer_options o;
  o.chunk_size = 1 << 30;
  o.chunk_interval = 200ms;
  const bytes payload(10, std::byte{1});
  mcap_writer w(path, o);
  const auto ch = w.add_channel(0, "/t", "x-raw");
  w.write(ch, 0, 100, 100, payload);
  w.write(ch, 1, 50, 50, payload);
  EXPECT_TRUE(chunks_of(read_file(path)).empty());
  std::this_thread::sleep_for(300ms);
  w.write(ch, 2, 10, 10, payload);  // the interval has passed: closes the chunk of messages 0 and 1 first
  w.flush_if_due();                 // the new chunk is not due yet
  auto chunks = chunks_of(read_file(path));
  ASSERT_EQ(chunks.size(), 1u);
  EXPECT_EQ(chunks[0].messages, 2u);
  EXPECT_EQ(chunks[0].start_time, 50u);
  EXPECT_EQ(chunks[0].end_time, 100u);
  std::this_thread::sleep_for(300ms);
  w.flush_if_due();  // now it is
  chunks = chunks_of(read_file(path));
  ASSERT_EQ(chunks.size(), 2u);
  EXPECT_EQ(chunks[1].messages, 1u);
  w.flush_if_due();  // nothing open: nothing to do
  w.close();
  EXPECT_EQ(chunks_of(read_file(path)).size(), 2u);
}

TEST(McapWriter, FlushLeavesEveryClosedChunkReadable) {
  temp_dir dir;
  const std::string path = dir.file("flush.mcap");
  writer_options o;
  o.chunk_interval = std::chrono::hours(1);
  mcap_writer w(path, o);
  const sample s = fill(w, 300, 3);
  w.flush();  // as if the process were killed right after
  mcap_reader r(path);
  read_result res;
  const auto got = read_all(r, &res);
  EXPECT_FALSE(res.complete);
  EXPECT_NE(res.stopped_because, "");
  expect_same_messages(got, s.messages, s.messages.size());
  EXPECT_EQ(r.attachments(), s.attachments);
  EXPECT_EQ(r.metadata(), s.metadata);
}

// ---- truncation and corruption ------------------------------------------------------------

/// Reads every cut of `file` (every `step` bytes, and the whole file) and checks that exactly
/// the messages of the chunks complete before the cut come back.
void check_cuts(const std::string& path, const bytes& file, const sample& s, std::size_t step, bool closed) {
  const auto chunks = chunks_of(file);
  ASSERT_GT(chunks.size(), 5u);
  std::vector<std::size_t> cuts;
  for (std::size_t cut = 0; cut < file.size(); cut += step)
    cuts.push_back(cut);
  for (const auto& c : chunks) {  // and right at, before and after every chunk end
    cuts.push_back(static_cast<std::size_t>(c.end) - 1);
    cuts.push_back(static_cast<std::size_t>(c.end));
    cuts.push_back(static_cast<std::size_t>(c.end) + 1);
  }
  cuts.push_back(file.size());
  for (const std::size_t cut : cuts) {
    SCOPED_TRACE("cut at byte " + std::to_string(cut) + " of " + std::to_string(file.size()));
    write_file(path, std::span(file).first(cut));
    if (cut < 8) {
      EXPECT_THROW(mcap_reader{path}, std::runtime_error);
      continue;
    }
    std::size_t expected = 0;
    for (const auto& c : chunks)
      if (c.end <= cut)
        expected += static_cast<std::size_t>(c.messages);
    mcap_reader r(path);
    read_result res;
    const auto got = read_all(r, &res);
    expect_same_messages(got, s.messages, expected);
    const bool whole = closed && cut == file.size();
    EXPECT_EQ(res.complete, whole);
    EXPECT_EQ(res.stopped_because.empty(), whole) << res.stopped_because;
  }
}

TEST(McapReader, ReadsEveryCutOfAnUnclosedFile) {
  temp_dir dir;
  const std::string path = dir.file("unclosed.mcap");
  writer_options o;
  o.chunk_size = 2000;
  o.chunk_interval = std::chrono::hours(1);
  bytes file;
  sample s;
  {
    mcap_writer w(path, o);
    s = fill(w, 400, 11);
    w.flush();
    file = read_file(path);  // what a writer killed now would leave
  }
  check_cuts(dir.file("cut.mcap"), file, s, 97, false);
}

TEST(McapReader, ReadsEveryCutOfAClosedFile) {
  temp_dir dir;
  const std::string path = dir.file("closed.mcap");
  writer_options o;
  o.chunk_compression = compression::lz4;
  o.chunk_size = 2000;
  sample s;
  {
    mcap_writer w(path, o);
    s = fill(w, 300, 12);
  }
  check_cuts(dir.file("cut.mcap"), read_file(path), s, 97, true);
}

TEST(McapReader, BadChunkCrcNamesTheFileAndChunk) {
  temp_dir dir;
  const std::string path = dir.file("flipped.mcap");
  writer_options o;
  o.chunk_compression = compression::none;
  o.chunk_size = 2000;
  {
    mcap_writer w(path, o);
    fill(w, 100, 5);
  }
  bytes file = read_file(path);
  const auto chunks = chunks_of(file);
  ASSERT_GE(chunks.size(), 2u);
  const chunk_seen& c = chunks[1];
  const auto at = static_cast<std::size_t>(c.records.data() - file.data()) + c.records.size() / 2;
  file[at] ^= std::byte{0x01};
  write_file(path, file);
  mcap_reader r(path);
  try {
    r.for_each_message([](const message_view&) {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("CRC"), std::string::npos) << what;
    EXPECT_NE(what.find(std::to_string(c.offset)), std::string::npos) << what;
  }
}

TEST(McapReader, CorruptCompressedChunkNamesTheFile) {
  for (const compression algo : {compression::zstd, compression::lz4}) {
    temp_dir dir;
    const std::string path = dir.file("flipped_" + name_of(algo) + ".mcap");
    writer_options o;
    o.chunk_compression = algo;
    {
      mcap_writer w(path, o);
      fill(w, 100, 5);
    }
    bytes file = read_file(path);
    const auto chunks = chunks_of(file);
    ASSERT_EQ(chunks.size(), 1u);
    const auto at = static_cast<std::size_t>(chunks[0].records.data() - file.data()) + chunks[0].records.size() / 2;
    file[at] ^= std::byte{0x10};
    write_file(path, file);
    mcap_reader r(path);
    try {
      r.for_each_message([](const message_view&) {});
      FAIL() << "no error for " << name_of(algo);
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
}

/// What a one-bit flip at each byte of a file must do to a read.
enum class flip_effect {
  must_fail,     ///< covered by a CRC the reader checks (a chunk's records, an attachment), or the magic
  fail_or_same,  ///< compressed chunk bytes (the decoder or the CRC of what it decoded fails, or it decodes the same);
                 ///< the summary's Schema and Channel records (read after the messages; a bad length fails)
  same,          ///< bytes no message depends on (times, indexes, statistics, the summary, the footer)
  anything,      ///< framing no CRC covers (record opcodes and lengths, sizes, header, metadata): no crash, no other error
};

struct flip_map {
  std::vector<flip_effect> effect;       ///< per byte of the file
  std::vector<std::uint64_t> crc_fields;  ///< where the chunks' and attachments' CRC fields start
};

/// The effect of flipping each byte of `file`, from the test's own parser.
flip_map flip_effects(std::span<const std::byte> file) {
  flip_map m{std::vector<flip_effect>(file.size(), flip_effect::anything), {}};
  std::vector<flip_effect>& fx = m.effect;
  auto mark = [&](std::uint64_t from, std::uint64_t n, flip_effect e) {
    std::fill_n(fx.begin() + static_cast<std::ptrdiff_t>(from), static_cast<std::ptrdiff_t>(n), e);
  };
  mark(0, 8, flip_effect::must_fail);  // opening magic
  bool summary = false;
  for (const raw_record& rec : records_of(file, 8)) {
    const std::uint64_t content = rec.offset + 9, n = rec.content.size();
    switch (rec.op) {
      case 0x06: {  // Chunk: start and end time, uncompressed size, CRC, compression, records
        field_reader r{rec.content};
        r.u64();
        r.u64();
        r.u64();
        mark(content, 16, flip_effect::same);
        mark(content + r.pos, 4, flip_effect::must_fail);
        m.crc_fields.push_back(content + r.pos);
        r.u32();
        const bool compressed = !r.str().empty();
        const std::uint64_t records = r.u64();
        mark(content + r.pos, records, compressed ? flip_effect::fail_or_same : flip_effect::must_fail);
        break;
      }
      case 0x09:  // Attachment: its CRC covers all of it
        mark(content, n, flip_effect::must_fail);
        m.crc_fields.push_back(content + n - 4);
        break;
      case 0x0F: summary = true; [[fallthrough]];                  // DataEnd (data_section_crc 0: not computed)
      case 0x07: case 0x08: case 0x0A: case 0x0B: case 0x0D: case 0x0E: case 0x02:
        mark(content, n, flip_effect::same);  // indexes, statistics, summary offsets, the footer
        break;
      case 0x03: case 0x04:  // Schema, Channel: in the summary, after every message (its CRC is not checked)
        if (summary) mark(content, n, flip_effect::fail_or_same);
        break;
      default: break;  // Header, Metadata
    }
    if (rec.op == 0x02) mark(rec.end(), 8, flip_effect::same);  // closing magic: the read stops early, all messages given
  }
  return m;
}

TEST(McapReader, SurvivesFlippedBytesAnywhere) {
  // Flips in bytes a CRC covers are detected; flips elsewhere give the same messages, or,
  // in framing no CRC covers, at most a std::runtime_error: never a crash or another error.
  constexpr int per_effect = 60;  // flips tried per effect and compression
  for (const compression algo : {compression::none, compression::zstd, compression::lz4}) {
    temp_dir dir;
    const std::string path = dir.file("fuzz_" + name_of(algo) + ".mcap");
    writer_options o;
    o.chunk_compression = algo;
    o.chunk_size = 1500;
    sample s;
    {
      mcap_writer w(path, o);
      s = fill(w, 60, 9, 80);
    }
    const bytes original = read_file(path);
    const flip_map fx = flip_effects(original);
    std::map<flip_effect, std::vector<std::size_t>> at_effect;
    for (std::size_t i = 0; i < fx.effect.size(); ++i)
      at_effect[fx.effect[i]].push_back(i);
    std::printf("%s: %zu bytes: %zu under a CRC, %zu compressed or summary, %zu unused, %zu framing\n", name_of(algo).c_str(), original.size(),
                at_effect[flip_effect::must_fail].size(), at_effect[flip_effect::fail_or_same].size(),
                at_effect[flip_effect::same].size(), at_effect[flip_effect::anything].size());
    ASSERT_GE(at_effect[flip_effect::must_fail].size(), algo == compression::none ? 1000u : 40u) << name_of(algo);
    ASSERT_GE(at_effect[flip_effect::same].size(), 200u) << name_of(algo);
    ASSERT_GE(at_effect[flip_effect::anything].size(), 50u) << name_of(algo);
    ASSERT_GE(at_effect[flip_effect::fail_or_same].size(), algo == compression::none ? 100u : 500u) << name_of(algo);
    std::mt19937 rng(1234);
    std::map<flip_effect, int> tried, failed;
    for (const auto& [effect, offsets] : at_effect) {
      for (int trial = 0; trial < per_effect && !offsets.empty(); ++trial) {
        const std::size_t at = offsets[rng() % offsets.size()];
        const unsigned bit = rng() % 8;
        bytes file = original;
        file[at] ^= static_cast<std::byte>(1u << bit);
        write_file(path, file);
        SCOPED_TRACE(name_of(algo) + ": flipped bit " + std::to_string(bit) + " of byte " + std::to_string(at));
        std::optional<std::string> error;
        std::vector<expected_message> got;
        std::vector<std::pair<std::string, std::string>> attachments;
        try {
          mcap_reader r(path);
          got = read_all(r);
          attachments = r.attachments();
        } catch (const std::runtime_error& e) {
          error = e.what();
          EXPECT_EQ(error->rfind("MCAP file " + path + ": ", 0), 0u) << *error;
        }
        ++tried[effect];
        failed[effect] += error ? 1 : 0;
        // A CRC flipped to 0 means "not computed": nothing to detect, nothing else changed.
        flip_effect want = effect;
        for (const std::uint64_t crc : fx.crc_fields)
          if (at >= crc && at < crc + 4 && field_reader{std::span<const std::byte>(file).subspan(crc, 4)}.u32() == 0)
            want = flip_effect::same;
        if (want == flip_effect::must_fail) {
          EXPECT_TRUE(error.has_value()) << "a flip under a CRC was not detected";
        }
        if (want == flip_effect::same) {
          EXPECT_FALSE(error.has_value()) << error.value_or("");
        }
        if ((want == flip_effect::same || want == flip_effect::fail_or_same) && !error) {
          expect_same_messages(got, s.messages, s.messages.size());
          EXPECT_EQ(attachments, s.attachments);
        }
      }
    }
    std::printf("%s: detected %d/%d flips under a CRC, %d/%d compressed or summary ones; %d/%d unused ones read; %d/%d framing ones failed\n",
                name_of(algo).c_str(), failed[flip_effect::must_fail], tried[flip_effect::must_fail], failed[flip_effect::fail_or_same],
                tried[flip_effect::fail_or_same], tried[flip_effect::same] - failed[flip_effect::same], tried[flip_effect::same],
                failed[flip_effect::anything], tried[flip_effect::anything]);
  }
}

TEST(McapReader, RejectsNonMcapFilesNamingThePath) {
  temp_dir dir;
  const std::string text = dir.file("notes.txt");
  write_file(text, as_span("this is not an MCAP file at all\n"));
  try {
    mcap_reader r(text);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos) << e.what();
  }
  const std::string missing = dir.file("missing.mcap");
  try {
    mcap_reader r(missing);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
}

// ---- misuse -------------------------------------------------------------------------------

TEST(McapWriter, CannotCreateNamesThePathAndTheError) {
  temp_dir dir;
  const std::string path = dir.file("no/such/dir/x.mcap");
  try {
    mcap_writer w(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
}

TEST(McapWriter, RejectsBadUse) {
  temp_dir dir;
  mcap_writer w(dir.file("misuse.mcap"));
  const bytes data(4);
  EXPECT_THROW(w.write(1, 0, 0, 0, data), std::invalid_argument);  // no channel yet
  EXPECT_THROW(w.add_channel(1, "/t", "cdr"), std::invalid_argument);  // no such schema
  const auto ch = w.add_channel(0, "/t", "cdr");
  EXPECT_THROW(w.write(0, 0, 0, 0, data), std::invalid_argument);
  EXPECT_THROW(w.write(static_cast<std::uint16_t>(ch + 1), 0, 0, 0, data), std::invalid_argument);
  w.write(ch, 0, 0, 0, data);

  mcap_writer moved(std::move(w));
  EXPECT_THROW(w.write(ch, 1, 0, 0, data), std::logic_error);  // NOLINT(bugprone-use-after-move)
  moved.close();
  EXPECT_THROW(moved.write(ch, 1, 0, 0, data), std::logic_error);
  EXPECT_THROW(moved.add_schema("s", "e", ""), std::logic_error);
  EXPECT_THROW(moved.attach("a", "b", 0, 0, data), std::logic_error);
  EXPECT_THROW(moved.metadata("m", {}), std::logic_error);
  moved.flush();  // harmless after close
  moved.close();
  EXPECT_EQ(moved.message_count(), 1u);
  try {
    moved.write(ch, 1, 0, 0, data);
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("closed"), std::string::npos) << e.what();
  }
}

// ---- no allocation per message ------------------------------------------------------------

TEST(McapWriter, WriteDoesNotAllocateOnceBuffersHaveGrown) {
  temp_dir dir;
  writer_options o;
  o.chunk_size = 1 << 22;
  o.chunk_interval = std::chrono::hours(1);
  mcap_writer w(dir.file("alloc.mcap"), o);
  const auto a = w.add_channel(0, "/a", "x-raw");
  const auto b = w.add_channel(0, "/b", "x-raw");
  const bytes payload(200, std::byte{7});
  auto burst = [&] {
    for (std::uint32_t i = 0; i < 2000; ++i)
      w.write(i % 3 == 0 ? a : b, i, 1000 - i % 7, i, payload);
  };
  burst();
  w.flush();  // the buffers keep their capacity
  std::uint64_t allocations = 0;
  {
    const armada::test::allocation_counter counter;
    burst();
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  w.close();
}

}  // namespace
