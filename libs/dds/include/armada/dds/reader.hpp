#pragma once
/// Typed data readers that read into caller-provided, reusable storage.
///
/// Storage choice: samples are taken into a `sample_buffer` owned by the caller, not
/// loaned. Cyclone deserialises into the existing samples and reuses each
/// sequence's buffer when it is large enough, so after the first take (or after
/// `reserve` on the slots) a take allocates nothing. Loans would not do that: on
/// 0.10.2 `dds_return_loan` frees the sequence contents of the loaned samples, so
/// every take reallocates every sequence (measured: 2 allocations per JointState).
/// Exception: for an invalid sample (dispose/unregister notification, `valid_data`
/// false) Cyclone clears the slot, so the next sample in that slot reallocates.
#include "armada/dds/entity.hpp"
#include "armada/dds/error.hpp"
#include "armada/dds/participant.hpp"
#include "armada/dds/qos.hpp"
#include "armada/dds/topic.hpp"

#include <dds/dds.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

struct ddsi_serdata;

namespace armada::dds {

/// All samples, in any sample/view/instance state.
inline constexpr std::uint32_t any_state = DDS_ANY_STATE;
/// Samples not read before, in any view/instance state.
inline constexpr std::uint32_t not_read_state =
    DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE;

template <topic_type T>
class reader;

/// Reusable storage for up to `capacity()` samples of `T` and their sample infos,
/// filled by `reader<T>::take`/`read`. Move-only; frees sequence buffers on
/// destruction. Element addresses are stable for the buffer's lifetime.
template <topic_type T>
class sample_buffer {
public:
  /// Allocates `capacity` zeroed samples (1 .. INT32_MAX). Throws
  /// `armada::dds::error` (BAD_PARAMETER) for a bad capacity, `std::bad_alloc`.
  explicit sample_buffer(std::size_t capacity) {
    if (capacity == 0 || capacity > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
      throw_error(DDS_RETCODE_BAD_PARAMETER, "sample_buffer: capacity must be in 1..INT32_MAX");
    samples_.resize(capacity);  // value-initialised: all zero, as Cyclone expects
    infos_.resize(capacity);
    ptrs_.reserve(capacity);
    for (auto& s : samples_)
      ptrs_.push_back(&s);
  }
  sample_buffer(const sample_buffer&) = delete;
  sample_buffer& operator=(const sample_buffer&) = delete;
  // Moving the vectors keeps their heap blocks, so `ptrs_` stays valid.
  sample_buffer(sample_buffer&& other) noexcept
      : samples_(std::move(other.samples_)),
        infos_(std::move(other.infos_)),
        ptrs_(std::move(other.ptrs_)),
        cdr_(std::move(other.cdr_)),
        size_(std::exchange(other.size_, 0)) {}
  sample_buffer& operator=(sample_buffer&& other) noexcept {
    if (this != &other) {
      free_contents();
      samples_ = std::move(other.samples_);
      infos_ = std::move(other.infos_);
      ptrs_ = std::move(other.ptrs_);
      cdr_ = std::move(other.cdr_);
      size_ = std::exchange(other.size_, 0);
    }
    return *this;
  }
  ~sample_buffer() { free_contents(); }

  [[nodiscard]] std::size_t capacity() const noexcept { return samples_.size(); }
  /// Number of samples delivered by the last take/read.
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }

  /// Sample `i` < size(); its fields are meaningful only when `valid(i)`.
  [[nodiscard]] const T& operator[](std::size_t i) const noexcept { return samples_[i]; }
  /// Sample info `i` < size(): valid_data, instance_handle, publication_handle, ...
  [[nodiscard]] const dds_sample_info_t& info(std::size_t i) const noexcept { return infos_[i]; }
  /// Whether sample `i` carries data (false for dispose/unregister notifications).
  [[nodiscard]] bool valid(std::size_t i) const noexcept { return infos_[i].valid_data; }

  /// Mutable slot `i` < capacity(), e.g. to `reserve` its sequences up front so
  /// that no take allocates. Do not touch while a take is in progress.
  [[nodiscard]] T& slot(std::size_t i) noexcept { return samples_[i]; }

  /// After `reader<T>::take_serialized`: sample `i`'s serialized form exactly as it
  /// travelled (CDR with its 4-byte encapsulation header); empty for invalid samples
  /// (dispose/unregister). Meaningful only right after a `take_serialized`, until the
  /// next take into this buffer.
  [[nodiscard]] std::span<const std::byte> serialized(std::size_t i) const noexcept {
    return i < cdr_.size() ? std::span<const std::byte>(cdr_[i]) : std::span<const std::byte>{};
  }

private:
  friend class reader<T>;

  void free_contents() noexcept {
    for (auto& s : samples_)
      dds_sample_free(&s, topic_traits<T>::descriptor, DDS_FREE_CONTENTS);
  }

  std::vector<T> samples_;
  std::vector<dds_sample_info_t> infos_;
  std::vector<void*> ptrs_;
  std::vector<std::vector<std::byte>> cdr_;  // serialized forms (take_serialized only)
  std::size_t size_ = 0;
};

/// Type-independent part of `reader<T>`.
class reader_base : public entity {
public:
  /// Number of currently matched writers. Throws `armada::dds::error`.
  [[nodiscard]] std::size_t matched_count() const;
  /// Polls (1 ms period) until at least `n` writers are matched; false on timeout.
  /// For start-up and tests, not for the step loop. Throws `armada::dds::error`.
  [[nodiscard]] bool wait_for_matched(std::size_t n, std::chrono::nanoseconds timeout) const;
  /// Blocks until the reader holds a sample not read before, or `timeout` passes.
  /// Returns whether such a sample is present. Throws `armada::dds::error`.
  [[nodiscard]] bool wait_for_data(std::chrono::nanoseconds timeout);

protected:
  reader_base(const subscriber& sub, const entity& tp, const dds_qos_t* q);
  /// dds_take_mask / dds_read_mask into `n` caller samples; returns the count.
  std::size_t fill(void** samples, dds_sample_info_t* infos, std::size_t n, std::uint32_t mask,
                   bool take);
  /// dds_takecdr into `n` slots: each valid sample's serialized bytes into `cdr[i]`
  /// (grown as needed, so steady state allocates nothing) and deserialised into
  /// `samples[i]`. A sample that fails to deserialise is reported as not valid.
  std::size_t fill_serialized(void** samples, dds_sample_info_t* infos, std::vector<std::byte>* cdr,
                              std::size_t n, std::uint32_t mask);

private:
  std::vector<ddsi_serdata*> serdata_;  // scratch for fill_serialized
  // A waitset on a read condition (not-read samples) backs the *_for calls.
  entity waitset_;
  entity not_read_;
};

/// A reader of samples of `T`. Not thread-safe: use one reader from one thread.
template <topic_type T>
class reader : public reader_base {
public:
  /// Throws `armada::dds::error`.
  reader(const subscriber& sub, const topic<T>& tp) : reader_base(sub, tp, nullptr) {}
  reader(const subscriber& sub, const topic<T>& tp, const qos& q) : reader_base(sub, tp, q.get()) {}

  /// Takes (removes) up to `buf.capacity()` samples in states `mask` into `buf`
  /// and returns how many (also `buf.size()`); 0 when none. Throws `armada::dds::error`.
  std::size_t take(sample_buffer<T>& buf, std::uint32_t mask = any_state) {
    return buf.size_ = fill(buf.ptrs_.data(), buf.infos_.data(), buf.capacity(), mask, true);
  }
  /// As `take`, and keeps each sample's serialized form (`buf.serialized(i)`), for
  /// recorders that store what travelled on the wire.
  std::size_t take_serialized(sample_buffer<T>& buf, std::uint32_t mask = any_state) {
    buf.cdr_.resize(buf.capacity());
    return buf.size_ = fill_serialized(buf.ptrs_.data(), buf.infos_.data(), buf.cdr_.data(), buf.capacity(), mask);
  }
  /// As `take`, but leaves the samples in the reader (marked read).
  std::size_t read(sample_buffer<T>& buf, std::uint32_t mask = any_state) {
    return buf.size_ = fill(buf.ptrs_.data(), buf.infos_.data(), buf.capacity(), mask, false);
  }
  /// Takes at once if samples are present; otherwise waits up to `timeout` for a
  /// new sample, then takes. Returns the count (0 on timeout).
  std::size_t take_for(sample_buffer<T>& buf, std::chrono::nanoseconds timeout,
                       std::uint32_t mask = any_state) {
    if (take(buf, mask) > 0 || !wait_for_data(timeout))
      return buf.size_;
    return take(buf, mask);
  }
  /// Waits up to `timeout` for a sample not read before, then reads samples in
  /// states `mask` (default: the not-read ones). Returns the count (0 on timeout).
  std::size_t read_for(sample_buffer<T>& buf, std::chrono::nanoseconds timeout,
                       std::uint32_t mask = not_read_state) {
    if (!wait_for_data(timeout)) {
      buf.size_ = 0;
      return 0;
    }
    return read(buf, mask);
  }
};

}  // namespace armada::dds
