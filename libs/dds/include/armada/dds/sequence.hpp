#pragma once
/// Helpers for idlc sequences (`{_maximum, _length, _buffer, _release}`).
///
/// Writing: `borrow` points a sequence at caller storage (no copy, no allocation);
/// the storage must stay valid until the write call returns.
/// Reading: Cyclone reuses a sequence's buffer when `_maximum` is large enough and
/// reallocates otherwise; `reserve` pre-sizes buffers so even the first take does
/// not allocate. Owned buffers come from `dds_alloc`, so `dds_sample_free` (used by
/// `sample_buffer`) releases them.
#include <dds/dds.h>

#include <algorithm>
#include <cstdint>
#include <new>
#include <span>
#include <type_traits>

namespace armada::dds {

/// An idlc-generated sequence struct.
template <class S>
concept dds_sequence = requires(S s) {
  { s._maximum } -> std::same_as<std::uint32_t&>;
  { s._length } -> std::same_as<std::uint32_t&>;
  { s._release } -> std::same_as<bool&>;
  requires std::is_pointer_v<decltype(s._buffer)>;
};

template <dds_sequence S>
using sequence_element_t = std::remove_pointer_t<decltype(S::_buffer)>;

/// The elements of `seq` (its first `_length`).
template <dds_sequence S>
[[nodiscard]] std::span<const sequence_element_t<S>> view(const S& seq) noexcept {
  return {seq._buffer, seq._length};
}

/// Points `seq` at `data` without copying, for writing. Frees a buffer `seq` owned.
/// `data.size()` must fit in uint32 (bounded sequences have far smaller bounds:
/// a write beyond the IDL bound fails with BAD_PARAMETER).
template <dds_sequence S>
void borrow(S& seq, std::span<const sequence_element_t<S>> data) noexcept {
  if (seq._release)
    dds_free(seq._buffer);
  // Cyclone never writes through the buffer of a sample being written.
  seq._buffer = const_cast<sequence_element_t<S>*>(data.data());
  seq._length = seq._maximum = static_cast<std::uint32_t>(data.size());
  seq._release = false;
}

/// Ensures `seq` owns a buffer for at least `n` elements, keeping its contents.
/// Throws `std::bad_alloc`.
template <dds_sequence S>
void reserve(S& seq, std::uint32_t n) {
  using E = sequence_element_t<S>;
  static_assert(std::is_trivially_copyable_v<E>, "reserve: elements must be trivially copyable");
  if (seq._release && seq._maximum >= n)
    return;
  auto* fresh = static_cast<E*>(dds_alloc(sizeof(E) * std::max<std::uint32_t>(n, 1)));
  if (fresh == nullptr)
    throw std::bad_alloc();
  const std::uint32_t keep = std::min(seq._length, n);
  std::copy_n(seq._buffer, keep, fresh);
  if (seq._release)
    dds_free(seq._buffer);
  seq._buffer = fresh;
  seq._maximum = n;
  seq._length = keep;
  seq._release = true;
}

/// Copies `data` into storage owned by `seq`, reusing its buffer when large enough.
/// Throws `std::bad_alloc`.
template <dds_sequence S>
void assign(S& seq, std::span<const sequence_element_t<S>> data) {
  const auto n = static_cast<std::uint32_t>(data.size());
  if (!seq._release || seq._maximum < n) {
    seq._length = 0;
    reserve(seq, n);
  }
  std::copy(data.begin(), data.end(), seq._buffer);
  seq._length = n;
}

}  // namespace armada::dds
