// mcap_reader: linear reading of MCAP files, tolerant of files cut short.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "armada/record/mcap.hpp"

namespace armada::record {

using namespace detail;

namespace {

/// Footer record with its prefix, then the closing magic.
constexpr std::size_t footer_size = record_prefix_size + 8 + 8 + 4;

std::string_view record_name(std::uint8_t op) {
  switch (static_cast<opcode>(op)) {
    case opcode::header: return "Header";
    case opcode::footer: return "Footer";
    case opcode::schema: return "Schema";
    case opcode::channel: return "Channel";
    case opcode::message: return "Message";
    case opcode::chunk: return "Chunk";
    case opcode::message_index: return "MessageIndex";
    case opcode::chunk_index: return "ChunkIndex";
    case opcode::attachment: return "Attachment";
    case opcode::attachment_index: return "AttachmentIndex";
    case opcode::statistics: return "Statistics";
    case opcode::metadata: return "Metadata";
    case opcode::metadata_index: return "MetadataIndex";
    case opcode::summary_offset: return "SummaryOffset";
    case opcode::data_end: return "DataEnd";
  }
  return "unknown";
}

constexpr std::uint64_t no_chunk = ~std::uint64_t{0};

/// Where a record is, for error messages.
std::string place(std::uint64_t at, std::uint64_t chunk_at) {
  if (chunk_at == no_chunk)
    return "at byte " + std::to_string(at);
  return "at offset " + std::to_string(at) + " in the chunk at byte " + std::to_string(chunk_at);
}

std::string as_string(std::span<const std::byte> b) { return {reinterpret_cast<const char*>(b.data()), b.size()}; }

}  // namespace

struct mcap_reader::impl {
  std::string path;
  int fd = -1;
  std::uint64_t size = 0;
  std::string profile, library;
  std::map<std::uint16_t, schema_info> schemas;
  std::map<std::uint16_t, channel_info> channels;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  std::vector<std::pair<std::string, std::string>> attachments;
  std::vector<std::byte> record;  ///< content of the record being read
  std::vector<std::byte> chunk;   ///< decompressed records of the chunk being read

  ~impl() {
    if (fd >= 0)
      ::close(fd);
  }

  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error("MCAP file " + path + ": " + what); }

  /// Reads up to n bytes at offset into dst; returns how many were read (fewer only at the end).
  std::size_t read_at(std::uint64_t offset, std::byte* dst, std::size_t n) const {
    std::size_t got = 0;
    while (got < n) {
      const ssize_t r = ::pread(fd, dst + got, n - got, static_cast<off_t>(offset + got));
      if (r < 0) {
        if (errno == EINTR)
          continue;
        fail(std::string("read failed: ") + std::strerror(errno));
      }
      if (r == 0)
        break;
      got += static_cast<std::size_t>(r);
    }
    return got;
  }
  /// Reads the n bytes at offset into `record`; false when the file ends first.
  bool read_record_content(std::uint64_t offset, std::uint64_t n) {
    if (n > size || offset > size - n)
      return false;
    record.resize(static_cast<std::size_t>(n));
    return read_at(offset, record.data(), record.size()) == record.size();
  }

  void on_schema(cursor c) {
    schema_info s;
    s.id = c.u16();
    s.name = c.string();
    s.encoding = c.string();
    s.data = as_string(c.bytes(c.u32()));
    if (s.id != 0)  // the spec says a Schema with id 0 is invalid and to be ignored
      schemas[s.id] = std::move(s);
  }
  void on_channel(cursor c) {
    channel_info ch;
    ch.id = c.u16();
    ch.schema_id = c.u16();
    ch.topic = c.string();
    ch.message_encoding = c.string();
    ch.metadata = c.string_map();
    channels[ch.id] = std::move(ch);
  }
  /// Parses a Message record and hands it on. It is at byte `at` of the file, or, when
  /// chunk_at != no_chunk, at offset `at` in the records of the chunk at byte chunk_at.
  void on_message(cursor c, const std::function<void(const message_view&)>& cb, std::uint64_t at,
                  std::uint64_t chunk_at = no_chunk) {
    message_view m;
    const std::uint16_t id = c.u16();
    m.sequence = c.u32();
    m.log_time = c.u64();
    m.publish_time = c.u64();
    m.data = c.bytes(c.remaining());
    const auto it = channels.find(id);
    if (it == channels.end())
      fail("the message " + place(at, chunk_at) + " is on channel " + std::to_string(id) +
           ", which has no Channel record before it");
    m.channel = &it->second;
    cb(m);
  }

  /// Reads a whole Chunk record (content in `record`, starting at file offset `at`).
  std::uint64_t on_chunk(std::uint64_t at, const std::function<void(const message_view&)>& cb) {
    cursor c(record);
    c.u64();  // message_start_time
    c.u64();  // message_end_time
    const std::uint64_t uncompressed_size = c.u64();
    const std::uint32_t uncompressed_crc = c.u32();
    const std::string algorithm = c.string();
    const std::span<const std::byte> compressed = c.bytes(c.u64());

    std::span<const std::byte> records = compressed;
    if (!algorithm.empty()) {
      try {
        decompress(algorithm, compressed, uncompressed_size, chunk);
      } catch (const std::runtime_error& e) {
        fail(std::string("cannot decompress the chunk at byte ") + std::to_string(at) + ": " + e.what());
      }
      records = chunk;
    } else if (compressed.size() != uncompressed_size) {
      fail("the uncompressed chunk at byte " + std::to_string(at) + " holds " + std::to_string(compressed.size()) +
           " bytes but says " + std::to_string(uncompressed_size));
    }
    if (uncompressed_crc != 0) {
      const std::uint32_t crc = crc32(records);
      if (crc != uncompressed_crc)
        fail("CRC mismatch in the chunk at byte " + std::to_string(at) + " (stored " + std::to_string(uncompressed_crc) +
             ", computed " + std::to_string(crc) + ")");
    }

    std::uint64_t messages = 0;
    cursor rc(records);
    while (!rc.empty()) {
      const std::size_t inner_at = rc.position();
      try {
        const std::uint8_t op = rc.u8();
        cursor body(rc.bytes(rc.u64()));
        switch (static_cast<opcode>(op)) {
          case opcode::schema: on_schema(body); break;
          case opcode::channel: on_channel(body); break;
          case opcode::message:
            on_message(body, cb, inner_at, at);
            ++messages;
            break;
          default: break;  // other records do not belong in chunks; skip them
        }
      } catch (const short_record& e) {
        fail("malformed record " + place(inner_at, at) + ": " + e.what());
      }
    }
    return messages;
  }

  void on_attachment(std::uint64_t at) {
    cursor c(record);
    c.u64();  // log_time
    c.u64();  // create_time
    std::string name = c.string();
    c.string();  // media_type
    const auto data = c.bytes(c.u64());
    const std::size_t crc_covers = c.position();
    const std::uint32_t stored = c.u32();
    if (stored != 0) {
      const std::uint32_t crc = crc32(std::span<const std::byte>(record).first(crc_covers));
      if (crc != stored)
        fail("CRC mismatch in the attachment \"" + name + "\" at byte " + std::to_string(at));
    }
    attachments.emplace_back(std::move(name), as_string(data));
  }

  /// Best effort: the Schema and Channel records of the summary, when the file ends with a
  /// valid Footer and magic. Anything odd is ignored; for_each_message reads the data section.
  void load_summary() {
    if (size < magic.size() + footer_size + magic.size())
      return;
    std::vector<std::byte> tail(footer_size + magic.size());
    const std::uint64_t footer_at = size - tail.size();
    if (read_at(footer_at, tail.data(), tail.size()) != tail.size())
      return;
    if (as_string(std::span<const std::byte>(tail).subspan(footer_size)) != magic)
      return;
    cursor f(tail);
    if (f.u8() != static_cast<std::uint8_t>(opcode::footer) || f.u64() != footer_size - record_prefix_size)
      return;
    const std::uint64_t summary_start = f.u64();
    if (summary_start == 0 || summary_start < magic.size() || summary_start >= footer_at)
      return;
    std::vector<std::byte> summary(static_cast<std::size_t>(footer_at - summary_start));
    if (read_at(summary_start, summary.data(), summary.size()) != summary.size())
      return;
    try {
      cursor c(summary);
      while (!c.empty()) {
        const std::uint8_t op = c.u8();
        const cursor body(c.bytes(c.u64()));
        if (op == static_cast<std::uint8_t>(opcode::schema))
          on_schema(body);
        else if (op == static_cast<std::uint8_t>(opcode::channel))
          on_channel(body);
      }
    } catch (const short_record&) {  // NOLINT(bugprone-empty-catch): a damaged summary is not fatal
    }
  }
};

mcap_reader::mcap_reader(const std::string& path) : p_(std::make_unique<impl>()) {
  impl& r = *p_;
  r.path = path;
  r.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (r.fd < 0)
    r.fail(std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(r.fd, &st) != 0)
    r.fail(std::string("cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    r.fail("not a regular file");
  r.size = static_cast<std::uint64_t>(st.st_size);

  std::byte head[magic.size() + record_prefix_size];
  const std::size_t got = r.read_at(0, head, sizeof head);
  if (got < magic.size() || as_string(std::span<const std::byte>(head, magic.size())) != magic)
    r.fail("not an MCAP file (bad magic)");
  if (got == sizeof head) {
    cursor c(std::span<const std::byte>(head).subspan(magic.size()));
    if (c.u8() != static_cast<std::uint8_t>(opcode::header))
      r.fail("not an MCAP file (no Header record after the magic)");
    if (r.read_record_content(sizeof head, c.u64())) {
      try {
        cursor h(r.record);
        r.profile = h.string();
        r.library = h.string();
      } catch (const short_record&) {
        r.fail("malformed Header record");
      }
    }
  }
  r.load_summary();
}

mcap_reader::~mcap_reader() = default;
mcap_reader::mcap_reader(mcap_reader&&) noexcept = default;
mcap_reader& mcap_reader::operator=(mcap_reader&&) noexcept = default;

read_result mcap_reader::for_each_message(const std::function<void(const message_view&)>& on_message) {
  if (!p_)
    throw std::logic_error("mcap_reader::for_each_message: the reader was moved from");
  impl& r = *p_;
  r.metadata.clear();
  r.attachments.clear();
  read_result result;
  auto stop = [&](std::string why) {
    result.stopped_because = std::move(why);
    return result;
  };

  std::uint64_t at = magic.size();
  bool first = true;
  for (;;) {
    if (at == r.size)
      return stop("the file ends at byte " + std::to_string(at) + " without a Footer");
    std::byte prefix[record_prefix_size];
    if (r.read_at(at, prefix, sizeof prefix) != sizeof prefix)
      return stop("truncated inside a record header at byte " + std::to_string(at));
    cursor pc(prefix);
    const std::uint8_t op = pc.u8();
    const std::uint64_t len = pc.u64();
    const std::uint64_t content_at = at + record_prefix_size;
    if (first && op != static_cast<std::uint8_t>(opcode::header))
      r.fail("the first record is not a Header");
    first = false;
    if (!r.read_record_content(content_at, len)) {
      if (op == static_cast<std::uint8_t>(opcode::chunk))
        return stop("truncated inside a chunk at byte " + std::to_string(at));
      return stop("truncated inside a " + std::string(record_name(op)) + " record at byte " + std::to_string(at));
    }

    try {
      switch (static_cast<opcode>(op)) {
        case opcode::schema: r.on_schema(cursor(r.record)); break;
        case opcode::channel: r.on_channel(cursor(r.record)); break;
        case opcode::message:
          r.on_message(cursor(r.record), on_message, at);
          ++result.messages;
          break;
        case opcode::chunk: result.messages += r.on_chunk(at, on_message); break;
        case opcode::attachment: r.on_attachment(at); break;
        case opcode::metadata: {
          cursor c(r.record);
          std::string name = c.string();
          r.metadata.emplace_back(std::move(name), c.string_map());
          break;
        }
        case opcode::footer: {
          char closing[magic.size()];
          const std::uint64_t magic_at = content_at + len;
          const std::size_t got = r.read_at(magic_at, reinterpret_cast<std::byte*>(closing), sizeof closing);
          if (got != sizeof closing)
            return stop("truncated inside the closing magic at byte " + std::to_string(magic_at));
          if (std::string_view(closing, sizeof closing) != magic)
            return stop("bad closing magic at byte " + std::to_string(magic_at));
          result.complete = true;
          return result;
        }
        default: break;  // Header, DataEnd, index and summary records: nothing to deliver
      }
    } catch (const short_record& e) {
      r.fail("malformed " + std::string(record_name(op)) + " record at byte " + std::to_string(at) + ": " + e.what());
    }
    at = content_at + len;
  }
}

const std::map<std::uint16_t, schema_info>& mcap_reader::schemas() const { return p_->schemas; }
const std::map<std::uint16_t, channel_info>& mcap_reader::channels() const { return p_->channels; }
const std::string& mcap_reader::profile() const { return p_->profile; }
const std::string& mcap_reader::library() const { return p_->library; }
std::vector<std::pair<std::string, std::map<std::string, std::string>>> mcap_reader::metadata() const {
  return p_->metadata;
}
std::vector<std::pair<std::string, std::string>> mcap_reader::attachments() const { return p_->attachments; }

}  // namespace armada::record
