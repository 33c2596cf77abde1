// mcap_writer: chunked, indexed MCAP files.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>

#include "armada/record/mcap.hpp"

#include <cstdio>

namespace armada::record {
namespace detail {

void put_string_map(std::vector<std::byte>& out, const std::map<std::string, std::string>& m) {
  const std::size_t at = out.size();
  put_u32(out, 0);
  for (const auto& [k, v] : m) {
    put_string(out, k);
    put_string(out, v);
  }
  const auto len = static_cast<std::uint32_t>(out.size() - at - 4);
  for (std::size_t i = 0; i < 4; ++i)
    out[at + i] = static_cast<std::byte>((len >> (8 * i)) & 0xFFu);
}

}  // namespace detail

using namespace detail;
using clock_type = std::chrono::steady_clock;

namespace {

struct attachment_index_entry {
  std::uint64_t offset, length, log_time, create_time, data_size;
  std::string name, media_type;
};

struct metadata_index_entry {
  std::uint64_t offset, length;
  std::string name;
};

struct channel_state {
  std::vector<std::byte> record;  ///< the serialized Channel record, repeated in the summary
  /// MessageIndex entries (log_time, offset in the uncompressed chunk) for the open chunk.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> index;
  std::uint64_t messages = 0;
};

}  // namespace

struct mcap_writer::impl {
  std::string path;
  writer_options opt;
  int fd = -1;
  bool closed = false;

  std::vector<std::byte> out;  ///< bytes not yet handed to the OS
  std::uint64_t written = 0;   ///< bytes already handed to the OS

  std::vector<std::vector<std::byte>> schemas;  ///< serialized Schema records; id = index + 1
  std::vector<channel_state> channels;          ///< id = index + 1

  // The open chunk.
  std::vector<std::byte> chunk;       ///< uncompressed records
  std::vector<std::byte> compressed;  ///< scratch for the compressed records
  std::vector<std::uint16_t> chunk_channels;  ///< channels with messages in the open chunk
  std::uint64_t chunk_start_time = 0, chunk_end_time = 0;
  clock_type::time_point chunk_opened{};

  // Summary material. The ChunkIndex records (one per chunk: a long run makes thousands an
  // hour) wait in an anonymous temporary file, not in memory, until the summary streams them.
  std::FILE* chunk_index_spool = nullptr;
  std::uint32_t chunk_index_count = 0;
  std::vector<std::byte> record_scratch;
  std::vector<attachment_index_entry> attachment_indexes;
  std::vector<metadata_index_entry> metadata_indexes;
  std::uint64_t message_count = 0, start_time = 0, end_time = 0;

  impl() = default;
  impl(const impl&) = delete;
  impl& operator=(const impl&) = delete;
  ~impl() {
    if (chunk_index_spool) std::fclose(chunk_index_spool);
  }

  [[nodiscard]] std::uint64_t offset() const { return written + out.size(); }

  [[noreturn]] void os_error(const char* what) const {
    throw std::runtime_error("MCAP file " + path + ": " + what + ": " + std::strerror(errno));
  }

  void write_all(std::span<const std::byte> b) {
    while (!b.empty()) {
      const ssize_t n = ::write(fd, b.data(), b.size());
      if (n < 0) {
        if (errno == EINTR)
          continue;
        os_error("write failed");
      }
      b = b.subspan(static_cast<std::size_t>(n));
      written += static_cast<std::uint64_t>(n);
    }
  }
  /// Hands `out` to the OS.
  void drain() {
    write_all(out);
    out.clear();
  }

  void require_open(const char* call) const {
    if (closed)
      throw std::logic_error(std::string("mcap_writer::") + call + ": " + path + " is already closed");
  }

  void close_chunk() {
    if (chunk.empty())
      return;
    const std::uint32_t crc = crc32(chunk);
    std::span<const std::byte> records = chunk;
    if (opt.chunk_compression != compression::none) {
      compress(opt.chunk_compression, chunk, compressed);
      records = compressed;
    }

    // Chunk record: the fields before `records` go through `out`, the records straight to the OS.
    const std::uint64_t chunk_offset = offset();
    const std::string_view name = compression_name(opt.chunk_compression);
    put_u8(out, static_cast<std::uint8_t>(opcode::chunk));
    put_u64(out, 8 + 8 + 8 + 4 + 4 + name.size() + 8 + records.size());
    put_u64(out, chunk_start_time);
    put_u64(out, chunk_end_time);
    put_u64(out, chunk.size());
    put_u32(out, crc);
    put_string(out, name);
    put_u64(out, records.size());
    drain();
    write_all(records);
    const std::uint64_t chunk_length = offset() - chunk_offset;

    // One MessageIndex per channel in the chunk, in channel order, entries in log-time order;
    // the chunk's ChunkIndex record is built alongside (its offsets to them) and spooled.
    std::sort(chunk_channels.begin(), chunk_channels.end());
    std::vector<std::byte>& ci = record_scratch;
    ci.clear();
    const std::size_t ci_at = begin_record(ci, opcode::chunk_index);
    put_u64(ci, chunk_start_time);
    put_u64(ci, chunk_end_time);
    put_u64(ci, chunk_offset);
    put_u64(ci, chunk_length);
    put_u32(ci, static_cast<std::uint32_t>(chunk_channels.size() * 10));
    const std::uint64_t index_start = offset();
    for (const std::uint16_t id : chunk_channels) {
      auto& entries = channels[id - 1u].index;
      std::sort(entries.begin(), entries.end());
      put_u16(ci, id);
      put_u64(ci, offset());
      const std::size_t at = begin_record(out, opcode::message_index);
      put_u16(out, id);
      put_u32(out, static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [log_time, at_in_chunk] : entries) {
        put_u64(out, log_time);
        put_u64(out, at_in_chunk);
      }
      end_record(out, at);
      entries.clear();
    }
    put_u64(ci, offset() - index_start);
    put_string(ci, compression_name(opt.chunk_compression));
    put_u64(ci, records.size());
    put_u64(ci, chunk.size());
    end_record(ci, ci_at);
    drain();
    spool(ci);

    chunk.clear();
    chunk_channels.clear();
  }

  /// Appends a ChunkIndex record to the spool (made on first use).
  void spool(std::span<const std::byte> record) {
    if (!chunk_index_spool && !(chunk_index_spool = std::tmpfile())) os_error("cannot make a temporary file for the chunk index");
    if (std::fwrite(record.data(), 1, record.size(), chunk_index_spool) != record.size()) os_error("cannot spool the chunk index");
    ++chunk_index_count;
  }
  /// Writes the spooled ChunkIndex records to the file, in blocks; returns their CRC chained on `crc`.
  std::uint32_t write_spooled_chunk_indexes(std::uint32_t crc) {
    if (!chunk_index_spool) return crc;
    if (std::fflush(chunk_index_spool) != 0 || std::fseek(chunk_index_spool, 0, SEEK_SET) != 0) os_error("cannot read the chunk index back");
    std::vector<std::byte> block(1 << 16);
    while (const std::size_t n = std::fread(block.data(), 1, block.size(), chunk_index_spool)) {
      const std::span<const std::byte> b(block.data(), n);
      crc = crc32_update(crc, b);
      write_all(b);
    }
    if (std::ferror(chunk_index_spool)) os_error("cannot read the chunk index back");
    return crc;
  }

  void write_summary_and_footer() {
    const std::size_t at = begin_record(out, opcode::data_end);
    put_u32(out, 0);  // data_section_crc: not computed
    end_record(out, at);
    drain();

    // The summary and summary offset sections are built in `out` so the CRC covers them exactly.
    const std::uint64_t summary_start = offset();
    struct group {
      opcode op;
      std::uint64_t start, length;
    };
    std::vector<group> groups;
    auto group_of = [&](opcode op, auto&& emit) {
      const std::uint64_t start = offset();
      emit();
      if (offset() != start)
        groups.push_back({op, start, offset() - start});
    };

    group_of(opcode::schema, [&] {
      for (const auto& s : schemas)
        put_bytes(out, s);
    });
    group_of(opcode::channel, [&] {
      for (const auto& c : channels)
        put_bytes(out, c.record);
    });
    group_of(opcode::statistics, [&] {
      const std::size_t a = begin_record(out, opcode::statistics);
      put_u64(out, message_count);
      put_u16(out, static_cast<std::uint16_t>(schemas.size()));
      put_u32(out, static_cast<std::uint32_t>(channels.size()));
      put_u32(out, static_cast<std::uint32_t>(attachment_indexes.size()));
      put_u32(out, static_cast<std::uint32_t>(metadata_indexes.size()));
      put_u32(out, chunk_index_count);
      put_u64(out, start_time);
      put_u64(out, end_time);
      std::uint32_t with_messages = 0;
      for (const auto& c : channels)
        with_messages += c.messages > 0 ? 1u : 0u;
      put_u32(out, with_messages * 10u);
      for (std::size_t i = 0; i < channels.size(); ++i) {
        if (channels[i].messages == 0)
          continue;
        put_u16(out, static_cast<std::uint16_t>(i + 1));
        put_u64(out, channels[i].messages);
      }
      end_record(out, a);
    });
    // The summary's CRC runs over what goes out: what `out` holds so far, then the spooled
    // chunk indexes as they stream to the file, then the rest in `out`.
    std::uint32_t crc = crc32(out);
    drain();
    group_of(opcode::chunk_index, [&] { crc = write_spooled_chunk_indexes(crc); });
    group_of(opcode::attachment_index, [&] {
      for (const auto& ai : attachment_indexes) {
        const std::size_t a = begin_record(out, opcode::attachment_index);
        put_u64(out, ai.offset);
        put_u64(out, ai.length);
        put_u64(out, ai.log_time);
        put_u64(out, ai.create_time);
        put_u64(out, ai.data_size);
        put_string(out, ai.name);
        put_string(out, ai.media_type);
        end_record(out, a);
      }
    });
    group_of(opcode::metadata_index, [&] {
      for (const auto& mi : metadata_indexes) {
        const std::size_t a = begin_record(out, opcode::metadata_index);
        put_u64(out, mi.offset);
        put_u64(out, mi.length);
        put_string(out, mi.name);
        end_record(out, a);
      }
    });

    const std::uint64_t summary_offset_start = offset();
    for (const group& g : groups) {
      const std::size_t a = begin_record(out, opcode::summary_offset);
      put_u8(out, static_cast<std::uint8_t>(g.op));
      put_u64(out, g.start);
      put_u64(out, g.length);
      end_record(out, a);
    }

    // Footer: the CRC covers the summary, the summary offsets and the footer up to summary_crc.
    put_u8(out, static_cast<std::uint8_t>(opcode::footer));
    put_u64(out, 8 + 8 + 4);
    put_u64(out, summary_start);
    put_u64(out, summary_offset_start);
    put_u32(out, crc32_update(crc, out));
    put_bytes(out, std::as_bytes(std::span<const char>(magic.data(), magic.size())));
    drain();
  }
};

mcap_writer::mcap_writer(const std::string& path, writer_options o) : p_(std::make_unique<impl>()) {
  p_->path = path;
  p_->opt = std::move(o);
  p_->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (p_->fd < 0)
    p_->os_error("cannot create");
  auto& out = p_->out;
  out.reserve(1 << 16);
  put_bytes(out, std::as_bytes(std::span<const char>(magic.data(), magic.size())));
  const std::size_t at = begin_record(out, opcode::header);
  put_string(out, p_->opt.profile);
  put_string(out, p_->opt.library);
  end_record(out, at);
  try {
    p_->drain();
  } catch (...) {
    ::close(p_->fd);
    throw;
  }
  p_->chunk.reserve(std::min<std::size_t>(p_->opt.chunk_size, std::size_t{64} << 20) + (1 << 12));
}

mcap_writer::~mcap_writer() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
}

mcap_writer::mcap_writer(mcap_writer&&) noexcept = default;
mcap_writer& mcap_writer::operator=(mcap_writer&& other) noexcept {
  if (this != &other) {
    try {
      close();
    } catch (...) {  // NOLINT(bugprone-empty-catch)
    }
    p_ = std::move(other.p_);
  }
  return *this;
}

mcap_writer::impl& mcap_writer::live(const char* call) {
  if (!p_)
    throw std::logic_error(std::string("mcap_writer::") + call + ": the writer was moved from");
  p_->require_open(call);
  return *p_;
}

std::uint16_t mcap_writer::add_schema(const std::string& name, const std::string& encoding, std::string_view data) {
  impl& w = live("add_schema");
  if (w.schemas.size() >= std::numeric_limits<std::uint16_t>::max())
    throw std::logic_error("mcap_writer::add_schema: too many schemas in " + w.path);
  const auto id = static_cast<std::uint16_t>(w.schemas.size() + 1);
  std::vector<std::byte> rec;
  const std::size_t at = begin_record(rec, opcode::schema);
  put_u16(rec, id);
  put_string(rec, name);
  put_string(rec, encoding);
  put_u32(rec, static_cast<std::uint32_t>(data.size()));
  put_bytes(rec, std::as_bytes(std::span<const char>(data.data(), data.size())));
  end_record(rec, at);
  put_bytes(w.out, rec);
  w.schemas.push_back(std::move(rec));
  return id;
}

std::uint16_t mcap_writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                       const std::string& message_encoding,
                                       const std::map<std::string, std::string>& metadata) {
  impl& w = live("add_channel");
  if (schema_id > w.schemas.size())
    throw std::invalid_argument("mcap_writer::add_channel: unknown schema id " + std::to_string(schema_id) +
                                " for topic " + topic + " in " + w.path);
  if (w.channels.size() >= std::numeric_limits<std::uint16_t>::max())
    throw std::logic_error("mcap_writer::add_channel: too many channels in " + w.path);
  const auto id = static_cast<std::uint16_t>(w.channels.size() + 1);
  channel_state c;
  const std::size_t at = begin_record(c.record, opcode::channel);
  put_u16(c.record, id);
  put_u16(c.record, schema_id);
  put_string(c.record, topic);
  put_string(c.record, message_encoding);
  put_string_map(c.record, metadata);
  end_record(c.record, at);
  put_bytes(w.out, c.record);
  w.channels.push_back(std::move(c));
  return id;
}

void mcap_writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                        std::uint64_t publish_time_ns, std::span<const std::byte> data) {
  impl& w = live("write");
  if (channel_id == 0 || channel_id > w.channels.size())
    throw std::invalid_argument("mcap_writer::write: unknown channel id " + std::to_string(channel_id) + " in " +
                                w.path);
  const auto now = clock_type::now();
  if (!w.chunk.empty() && now - w.chunk_opened >= w.opt.chunk_interval)
    w.close_chunk();
  if (w.chunk.empty()) {
    w.chunk_opened = now;
    w.chunk_start_time = log_time_ns;
    w.chunk_end_time = log_time_ns;
  }
  channel_state& c = w.channels[channel_id - 1u];
  if (c.index.empty())
    w.chunk_channels.push_back(channel_id);
  c.index.emplace_back(log_time_ns, w.chunk.size());

  auto& out = w.chunk;
  put_u8(out, static_cast<std::uint8_t>(opcode::message));
  put_u64(out, 2 + 4 + 8 + 8 + data.size());
  put_u16(out, channel_id);
  put_u32(out, sequence);
  put_u64(out, log_time_ns);
  put_u64(out, publish_time_ns);
  put_bytes(out, data);

  w.chunk_start_time = std::min(w.chunk_start_time, log_time_ns);
  w.chunk_end_time = std::max(w.chunk_end_time, log_time_ns);
  w.start_time = w.message_count == 0 ? log_time_ns : std::min(w.start_time, log_time_ns);
  w.end_time = w.message_count == 0 ? log_time_ns : std::max(w.end_time, log_time_ns);
  ++w.message_count;
  ++c.messages;
  if (w.chunk.size() >= w.opt.chunk_size)
    w.close_chunk();
}

void mcap_writer::attach(const std::string& name, const std::string& media_type, std::uint64_t log_time_ns,
                         std::uint64_t create_time_ns, std::span<const std::byte> data) {
  impl& w = live("attach");
  attachment_index_entry ai{w.offset(), 0, log_time_ns, create_time_ns, data.size(), name, media_type};
  // The fields before `data` go through `out`; data goes straight to the OS; the CRC covers all.
  auto& out = w.out;
  put_u8(out, static_cast<std::uint8_t>(opcode::attachment));
  put_u64(out, 8 + 8 + 4 + name.size() + 4 + media_type.size() + 8 + data.size() + 4);
  const std::size_t fields = out.size();
  put_u64(out, log_time_ns);
  put_u64(out, create_time_ns);
  put_string(out, name);
  put_string(out, media_type);
  put_u64(out, data.size());
  const std::uint32_t crc = crc32_update(crc32(std::span(out).subspan(fields)), data);
  w.drain();
  w.write_all(data);
  put_u32(out, crc);
  w.drain();
  ai.length = w.offset() - ai.offset;
  w.attachment_indexes.push_back(std::move(ai));
}

void mcap_writer::metadata(const std::string& name, const std::map<std::string, std::string>& values) {
  impl& w = live("metadata");
  metadata_index_entry mi{w.offset(), 0, name};
  const std::size_t at = begin_record(w.out, opcode::metadata);
  put_string(w.out, name);
  put_string_map(w.out, values);
  end_record(w.out, at);
  w.drain();
  mi.length = w.offset() - mi.offset;
  w.metadata_indexes.push_back(std::move(mi));
}

void mcap_writer::flush_if_due() {
  if (!p_ || p_->closed)
    return;
  if (!p_->chunk.empty() && clock_type::now() - p_->chunk_opened >= p_->opt.chunk_interval)
    p_->close_chunk();
}

void mcap_writer::flush() {
  if (!p_ || p_->closed)
    return;
  p_->close_chunk();
  p_->drain();
}

void mcap_writer::close() {
  if (!p_ || p_->closed)
    return;
  impl& w = *p_;
  w.closed = true;  // even if what follows fails: the file is then unusable anyway
  try {
    w.close_chunk();
    w.write_summary_and_footer();
  } catch (...) {
    ::close(w.fd);
    w.fd = -1;
    throw;
  }
  const int rc = ::close(w.fd);
  w.fd = -1;
  if (rc != 0)
    w.os_error("close failed");
}

std::uint64_t mcap_writer::message_count() const { return p_ ? p_->message_count : 0; }

}  // namespace armada::record
