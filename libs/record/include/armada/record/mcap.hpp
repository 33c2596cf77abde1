#pragma once
/// MCAP recording files (https://mcap.dev/spec), written and read by the project's own code.
///
/// The writer always produces chunked, indexed files:
///
///     Magic Header
///     (Schema | Channel | Attachment | Metadata | Chunk MessageIndex...)*   data section
///     DataEnd
///     Schema* Channel* Statistics ChunkIndex* AttachmentIndex* MetadataIndex*   summary section
///     SummaryOffset*                                                        one per non-empty group
///     Footer Magic
///
/// Schema and Channel records go into the data section (outside chunks) as soon as they are
/// added, so a file cut short still describes every channel its complete chunks use; they are
/// repeated in the summary. The reader reads the data section linearly, so it also reads files
/// whose writer was killed before close().
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace armada::record {

/// Chunk compression. lz4 is the LZ4 *frame* format, as the spec requires.
enum class compression { none, zstd, lz4 };

struct writer_options {
  compression chunk_compression = compression::zstd;
  /// A chunk is closed when its uncompressed records reach this many bytes...
  std::size_t chunk_size = 1 << 20;
  /// ...or when this much wall time has passed since its first message (checked on every
  /// write() before the message is added, and by flush_if_due()).
  std::chrono::milliseconds chunk_interval{250};
  std::string profile;                ///< Header.profile ("" is fine)
  std::string library = "armada";     ///< Header.library
};

/// Writes one MCAP file. Move-only; not thread-safe.
///
/// Bytes are handed to the OS (write(2)) whenever a chunk closes, and by attach(), metadata(),
/// flush() and close(); so a process killed with SIGKILL leaves every closed chunk on disk.
class mcap_writer {
public:
  /// Creates (truncates) the file and writes the magic and Header. Throws std::runtime_error
  /// naming the path and the OS error.
  explicit mcap_writer(const std::string& path, writer_options o = {});
  ~mcap_writer();  ///< close()s; never throws (errors are swallowed)
  mcap_writer(mcap_writer&&) noexcept;
  mcap_writer& operator=(mcap_writer&&) noexcept;
  mcap_writer(const mcap_writer&) = delete;
  mcap_writer& operator=(const mcap_writer&) = delete;

  /// Returns the new schema's id (1, 2, ...).
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, std::string_view data);
  /// Returns the new channel's id (1, 2, ...). schema_id 0 means "no schema"; any other value
  /// must come from add_schema() (else std::invalid_argument).
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Adds one message to the open chunk. Log times need not be ordered. No heap allocation per
  /// message once the buffers have grown. Unknown channel: std::invalid_argument.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, std::span<const std::byte> data);
  /// Writes an Attachment record (outside chunks, with its CRC) and hands it to the OS.
  void attach(const std::string& name, const std::string& media_type, std::uint64_t log_time_ns,
              std::uint64_t create_time_ns, std::span<const std::byte> data);
  /// Writes a Metadata record (outside chunks) and hands it to the OS.
  void metadata(const std::string& name, const std::map<std::string, std::string>& values);

  /// Closes the open chunk if chunk_interval has passed since its first message.
  void flush_if_due();
  /// Closes the open chunk now and hands every byte to the OS (no fsync).
  void flush();
  /// Writes DataEnd, the summary, the SummaryOffset records, Footer and magic, and closes the
  /// file. Idempotent. After close(), flush() and flush_if_due() do nothing and the other
  /// writing calls throw std::logic_error.
  void close();

  [[nodiscard]] std::uint64_t message_count() const;

private:
  struct impl;
  impl& live(const char* call);  ///< the state, if not moved from and not closed (else std::logic_error)
  std::unique_ptr<impl> p_;
};

struct schema_info {
  std::uint16_t id = 0;
  std::string name, encoding;
  std::string data;
};

struct channel_info {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

/// One message, valid only during the callback (data points into the reader's buffers).
struct message_view {
  const channel_info* channel = nullptr;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::span<const std::byte> data;
};

struct read_result {
  std::uint64_t messages = 0;
  bool complete = false;         ///< the Footer was reached and the closing magic is valid
  std::string stopped_because;   ///< empty when complete, else e.g. "truncated inside a chunk at byte N"
};

/// Reads an MCAP file. Move-only.
class mcap_reader {
public:
  /// Checks the magic, reads the Header and, when the file has a valid Footer, the Schema and
  /// Channel records of its summary. Throws std::runtime_error naming the path when the file
  /// cannot be read or is not an MCAP file.
  explicit mcap_reader(const std::string& path);
  ~mcap_reader();
  mcap_reader(mcap_reader&&) noexcept;
  mcap_reader& operator=(mcap_reader&&) noexcept;
  mcap_reader(const mcap_reader&) = delete;
  mcap_reader& operator=(const mcap_reader&) = delete;

  /// Reads the data section linearly and calls on_message for every message, in file order.
  /// Chunks are decompressed and their CRCs checked; a message is delivered only once its whole
  /// chunk has been read. Stops cleanly at the end of the last complete record when the file is
  /// cut short (see read_result). Throws std::runtime_error naming the file and the byte offset
  /// on a bad CRC, an undecodable chunk or a malformed record. Can be called again.
  read_result for_each_message(const std::function<void(const message_view&)>& on_message);

  [[nodiscard]] const std::map<std::uint16_t, schema_info>& schemas() const;
  [[nodiscard]] const std::map<std::uint16_t, channel_info>& channels() const;
  [[nodiscard]] const std::string& profile() const;  ///< Header.profile
  [[nodiscard]] const std::string& library() const;  ///< Header.library
  /// Metadata records (name, values) in file order; filled by for_each_message.
  [[nodiscard]] std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata() const;
  /// Attachments (name, data) in file order; filled by for_each_message.
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> attachments() const;

private:
  struct impl;
  std::unique_ptr<impl> p_;
};

// ---------------------------------------------------------------------------------------------
// Internals shared by the writer and the reader (not part of the API).
namespace detail {

/// Record opcodes (spec section "Records").
enum class opcode : std::uint8_t {
  header = 0x01,
  footer = 0x02,
  schema = 0x03,
  channel = 0x04,
  message = 0x05,
  chunk = 0x06,
  message_index = 0x07,
  chunk_index = 0x08,
  attachment = 0x09,
  attachment_index = 0x0A,
  statistics = 0x0B,
  metadata = 0x0C,
  metadata_index = 0x0D,
  summary_offset = 0x0E,
  data_end = 0x0F,
};

/// The 8 bytes that open and close every MCAP file: 0x89 "MCAP" '0' '\r' '\n'.
inline constexpr std::string_view magic{"\x89MCAP0\r\n", 8};
/// opcode (1) + content length (8).
inline constexpr std::size_t record_prefix_size = 9;

/// CRC-32 as the spec uses it (ISO-HDLC / zlib: reflected polynomial 0xEDB88320, initial value
/// and final xor 0xFFFFFFFF). crc32_update chains: crc32(a+b) == crc32_update(crc32(a), b).
std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::byte> data);
inline std::uint32_t crc32(std::span<const std::byte> data) { return crc32_update(0, data); }

/// "", "zstd" or "lz4", as written in Chunk.compression.
std::string_view compression_name(compression c);
/// Replaces out with in compressed by c (c != none). Throws std::runtime_error on failure.
void compress(compression c, std::span<const std::byte> in, std::vector<std::byte>& out);
/// Replaces out with in decompressed by the named algorithm ("zstd" or "lz4"), which must give
/// exactly uncompressed_size bytes. Throws std::runtime_error saying what is wrong.
void decompress(std::string_view algorithm, std::span<const std::byte> in, std::uint64_t uncompressed_size,
                std::vector<std::byte>& out);

// ---- little-endian encoding (spec section "Serialization") ----

template <typename T>
void put_le(std::vector<std::byte>& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out.push_back(static_cast<std::byte>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xFFu));
}
inline void put_u8(std::vector<std::byte>& out, std::uint8_t v) { put_le(out, v); }
inline void put_u16(std::vector<std::byte>& out, std::uint16_t v) { put_le(out, v); }
inline void put_u32(std::vector<std::byte>& out, std::uint32_t v) { put_le(out, v); }
inline void put_u64(std::vector<std::byte>& out, std::uint64_t v) { put_le(out, v); }
inline void put_bytes(std::vector<std::byte>& out, std::span<const std::byte> b) {
  out.insert(out.end(), b.begin(), b.end());
}
/// String: uint32 byte length, then the bytes.
inline void put_string(std::vector<std::byte>& out, std::string_view s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  put_bytes(out, std::as_bytes(std::span<const char>(s.data(), s.size())));
}
/// Map<string, string>: uint32 byte length of the entries, then key, value, key, value...
void put_string_map(std::vector<std::byte>& out, const std::map<std::string, std::string>& m);

/// Appends an opcode and a placeholder content length; returns where the length goes.
inline std::size_t begin_record(std::vector<std::byte>& out, opcode op) {
  put_u8(out, static_cast<std::uint8_t>(op));
  const std::size_t at = out.size();
  put_u64(out, 0);
  return at;
}
/// Overwrites the placeholder at `at` with the length of everything appended since.
inline void end_record(std::vector<std::byte>& out, std::size_t at) {
  const std::uint64_t len = out.size() - at - 8;
  for (std::size_t i = 0; i < 8; ++i)
    out[at + i] = static_cast<std::byte>((len >> (8 * i)) & 0xFFu);
}

/// A field ran past the end of its record.
struct short_record : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Bounds-checked little-endian decoding of one record's content; throws short_record.
class cursor {
public:
  explicit cursor(std::span<const std::byte> b) : b_(b) {}
  [[nodiscard]] bool empty() const { return pos_ == b_.size(); }
  [[nodiscard]] std::size_t remaining() const { return b_.size() - pos_; }
  [[nodiscard]] std::size_t position() const { return pos_; }

  std::span<const std::byte> bytes(std::uint64_t n) {
    if (n > remaining())
      throw short_record("field runs past the end of the record");
    const auto s = b_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  template <typename T>
  T le() {
    const auto s = bytes(sizeof(T));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i)
      v |= static_cast<std::uint64_t>(s[i]) << (8 * i);
    return static_cast<T>(v);
  }
  std::uint8_t u8() { return le<std::uint8_t>(); }
  std::uint16_t u16() { return le<std::uint16_t>(); }
  std::uint32_t u32() { return le<std::uint32_t>(); }
  std::uint64_t u64() { return le<std::uint64_t>(); }
  std::string string() {
    const auto s = bytes(u32());
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }
  /// The content of a uint32-length-prefixed Map or Array, as its own cursor.
  cursor prefixed() { return cursor(bytes(u32())); }
  std::map<std::string, std::string> string_map() {
    cursor c = prefixed();
    std::map<std::string, std::string> m;
    while (!c.empty()) {
      std::string k = c.string();
      m[std::move(k)] = c.string();
    }
    return m;
  }

private:
  std::span<const std::byte> b_;
  std::size_t pos_ = 0;
};

}  // namespace detail
}  // namespace armada::record
