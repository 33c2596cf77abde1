// CRC-32 (ISO-HDLC, the zlib one), table-driven, one byte at a time.
#include <array>

#include "armada/record/mcap.hpp"

namespace armada::record::detail {
namespace {

constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k)
      c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> table = make_table();

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::byte> data) {
  std::uint32_t c = ~crc;
  for (const std::byte b : data)
    c = table[(c ^ static_cast<std::uint32_t>(b)) & 0xFFu] ^ (c >> 8);
  return ~c;
}

}  // namespace armada::record::detail
