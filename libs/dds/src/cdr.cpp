#include "armada/dds/cdr.hpp"

#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdint>
#include <cstdio>
#include <cstring>

namespace armada::dds::detail {

bool decode_cdr(std::span<const std::byte> bytes, void* sample, const dds_topic_descriptor_t* desc,
                const dds_topic_descriptor_t* xcdr1_desc, std::vector<unsigned char>& scratch, std::string& why) {
  if (bytes.size() < 4) {
    why = "shorter than the 4-byte encapsulation header (" + std::to_string(bytes.size()) + " bytes)";
    return false;
  }
  // Encapsulation identifier, big-endian: CDR_BE 0, CDR_LE 1, CDR2_BE 6, CDR2_LE 7,
  // D_CDR2_BE 8, D_CDR2_LE 9 (PL_* are not used by these types).
  const unsigned id = (std::to_integer<unsigned>(bytes[0]) << 8) | std::to_integer<unsigned>(bytes[1]);
  std::uint32_t xcdr = 0;
  bool big_endian = false;
  switch (id) {
    case 0x0000: xcdr = 1; big_endian = true; break;
    case 0x0001: xcdr = 1; break;
    case 0x0006: case 0x0008: xcdr = 2; big_endian = true; break;
    case 0x0007: case 0x0009: xcdr = 2; break;
    default:
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%04x", id);
      why = std::string("unsupported encapsulation ") + hex;
      return false;
  }
  const bool host_big_endian = DDSRT_ENDIAN == DDSRT_BIG_ENDIAN;
  if (bytes.size() == 4) {
    // Every wire type has a header: an empty payload is never a sample (and Cyclone's
    // normalizer must not be handed a null buffer).
    why = "no payload after the 4-byte encapsulation header";
    return false;
  }
  if (bytes.size() - 4 > UINT32_MAX) {
    why = "longer than 4 GiB (" + std::to_string(bytes.size()) + " bytes)";
    return false;
  }
  const auto size = static_cast<std::uint32_t>(bytes.size() - 4);
  // The same C struct either way: only the serializer ops differ (no DLC/DHEADER in XCDR1).
  const std::uint32_t* ops = xcdr == 1 && xcdr1_desc != nullptr ? xcdr1_desc->m_ops : desc->m_ops;
  // Zeros after the payload: Cyclone 0.10.2's normalizer accepts an appendable struct whose
  // last member starts inside its DHEADER's extent and runs past it (found by fuzzing:
  // tests/fuzz/regressions/cdr/), and its reader then reads that member to its end. The pad
  // keeps that read inside this buffer (one member is at most a bounded sequence:
  // 8192 x 8 bytes, LinkFaultLog), and the read's extent is checked below.
  constexpr std::uint32_t pad = 8192 * 8 + 64;
  scratch.assign(std::size_t{size} + pad, 0);
  std::memcpy(scratch.data(), bytes.data() + 4, size);
  std::uint32_t off = 0;
  // Checks every length and bound against the type before anything is read (and swaps
  // the byte order if needed), so malformed input cannot make the reader overrun.
  if (dds_stream_normalize_data(reinterpret_cast<char*>(scratch.data()), &off, size, big_endian != host_big_endian, xcdr,
                                ops) == nullptr) {
    why = "malformed or truncated XCDR" + std::to_string(xcdr) + " data (" + std::to_string(size) + " bytes)";
    return false;
  }
  dds_istream_t is;
  dds_istream_init(&is, size, scratch.data(), xcdr);
  dds_stream_read(&is, static_cast<char*>(sample), ops);
  const std::uint32_t read_to = is.m_index;
  dds_istream_fini(&is);
  if (read_to > off) {
    // The reader went past what was validated: what it read there is not a sample.
    dds_sample_free(sample, desc, DDS_FREE_CONTENTS);
    std::memset(sample, 0, desc->m_size);
    why = "a member runs past the end of its struct (" + std::to_string(read_to) + " > " + std::to_string(off) + " bytes)";
    return false;
  }
  why.clear();
  return true;
}

}  // namespace armada::dds::detail
