#pragma once
/// Decoding of serialized samples (as `reader<T>::take_serialized` or a recording holds
/// them) back into `T`, without any DDS entity: for tools that read recordings.
#include "armada/dds/topic.hpp"

#include <dds/dds.h>

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace armada::dds {

namespace detail {
/// Validates `bytes` (4-byte encapsulation header + XCDR1/XCDR2 payload, either byte
/// order) against the type's serializer ops and reads it into `sample` (whose previous
/// contents are reused or freed as Cyclone does on take). XCDR1 payloads (encapsulations
/// 0x0000, 0x0001: what a participant of `data_representation::xcdr1` or Fast DDS sends)
/// are read with the ops of `xcdr1_desc` when it is given (the @final variant of the same
/// C type: Cyclone 0.10.2 refuses XCDR1 with an @appendable type's ops), else with
/// `desc`'s. On failure returns false and says why in `why`; `sample` is then left as it
/// was, except when the bytes pass Cyclone's validation but its reader would run past
/// them: then `sample` is emptied (zero-initialised, its storage freed).
bool decode_cdr(std::span<const std::byte> bytes, void* sample, const dds_topic_descriptor_t* desc,
                const dds_topic_descriptor_t* xcdr1_desc, std::vector<unsigned char>& scratch, std::string& why);
}  // namespace detail

/// Decodes serialized samples of `T`. Reuses its scratch buffer; not thread-safe.
template <topic_type T>
class cdr_decoder {
public:
  /// Decodes `bytes` into `out` (a zero-initialised `T`, or one decoded before: its
  /// sequence storage is reused; free it with `dds_sample_free(&out, desc, DDS_FREE_CONTENTS)`).
  /// Reads XCDR2 and XCDR1 (with the type's XCDR1 descriptor, if it has one) alike.
  /// Returns false for malformed or truncated bytes, with the reason in `error()`.
  bool decode(std::span<const std::byte> bytes, T& out) {
    return detail::decode_cdr(bytes, &out, topic_traits<T>::descriptor, xcdr1_descriptor_of<T>(), scratch_, error_);
  }
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

private:
  std::vector<unsigned char> scratch_;
  std::string error_;
};

}  // namespace armada::dds
