#pragma once
// A bounded FIFO of variable-size records in one preallocated buffer. Every record is
// contiguous (a record that does not fit before the end wraps to the start and the tail
// of the buffer is skipped), so the front record can be handed to one socket write while
// records are appended behind it. Not thread-safe: the owner locks.
#include <cstddef>
#include <cstring>
#include <memory>
#include <span>

namespace armada::live::detail {

class byte_ring {
public:
  explicit byte_ring(std::size_t capacity) : buf_(std::make_unique<std::byte[]>(capacity)), cap_(capacity) {}

  /// n contiguous bytes at the back, or nullptr when they do not fit.
  std::byte* reserve(std::size_t n) noexcept {
    if (n == 0 || n > cap_) return nullptr;
    if (used_ == 0) head_ = tail_ = 0, wrap_ = npos;
    if (wrap_ == npos) {  // data in [head_, tail_); free [tail_, cap_) and [0, head_)
      if (cap_ - tail_ >= n) return take(tail_, n);
      if (head_ >= n) {
        wrap_ = tail_;
        used_ += cap_ - tail_;  // the skipped end counts as used until the reader passes it
        tail_ = 0;
        return take(0, n);
      }
      return nullptr;
    }
    // wrapped: data in [head_, wrap_) and [0, tail_); free [tail_, head_)
    if (head_ - tail_ >= n) return take(tail_, n);
    return nullptr;
  }

  /// The oldest record (as many bytes as were reserved for it), or nullptr when empty.
  [[nodiscard]] std::byte* front() noexcept { return used_ == 0 ? nullptr : &buf_[head_]; }

  /// Removes the oldest record, which was reserved with n bytes.
  void pop(std::size_t n) noexcept {
    head_ += n;
    used_ -= n;
    if (wrap_ != npos && head_ == wrap_) {
      used_ -= cap_ - wrap_;
      head_ = 0;
      wrap_ = npos;
    }
    if (used_ == 0) head_ = tail_ = 0, wrap_ = npos;
  }

  [[nodiscard]] std::size_t used() const noexcept { return used_; }
  [[nodiscard]] bool empty() const noexcept { return used_ == 0; }
  [[nodiscard]] std::size_t capacity() const noexcept { return cap_; }

private:
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::byte* take(std::size_t at, std::size_t n) noexcept {
    tail_ = at + n;
    used_ += n;
    return &buf_[at];
  }

  std::unique_ptr<std::byte[]> buf_;
  std::size_t cap_;
  std::size_t head_ = 0, tail_ = 0, used_ = 0;
  std::size_t wrap_ = npos;  // where the data before the wrap ends (npos: not wrapped)
};

}  // namespace armada::live::detail
