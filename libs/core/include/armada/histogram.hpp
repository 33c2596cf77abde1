#pragma once
/// Percentiles of a stream of durations in fixed memory, for runs of any length: a
/// log-linear histogram (HdrHistogram's layout) of whole nanoseconds. Below 64 ns every
/// nanosecond has its bucket; above, each power of two [2^e, 2^(e+1)) is cut into 64 equal
/// buckets, so a bucket is at most 1/64 of its values wide. percentile() returns the middle
/// of the bucket that holds the sample of that rank: within 0.5 ns + 1/128 of the value of
/// the exact percentile of the sorted samples (0.8 % relative resolution). Values from
/// 2^50 ns (13 days) on share the last bucket; max() is exact. 2 880 counters (23 kB); add()
/// is a few instructions and never allocates.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace armada {

class duration_histogram {
public:
  static constexpr int sub_bits = 6;                  // 64 buckets per power of two
  static constexpr int top_exponent = 50;             // [2^49, 2^50) is the last range
  static constexpr std::size_t buckets = (1u << sub_bits) * (top_exponent - sub_bits + 1);

  /// Counts one duration [ns]; negative and NaN count as 0.
  void add(double ns) noexcept {
    const double v = std::isnan(ns) ? 0.0 : std::max(0.0, ns);
    if (v > max_) max_ = v;
    ++count_;
    ++counts_[index(v >= 0x1p62 ? std::uint64_t{1} << 62 : static_cast<std::uint64_t>(std::llround(v)))];
  }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] double max() const noexcept { return max_; }
  /// The p-th percentile (0 <= p <= 1) as the sorted samples' element at rank
  /// floor(p (count - 1)) would be, to the resolution above [ns]; 0 with no sample.
  [[nodiscard]] double percentile(double p) const noexcept {
    if (count_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(count_ - 1));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < buckets; ++i) {
      seen += counts_[i];
      if (seen > rank) return std::min(middle(i), max_);
    }
    return max_;
  }

private:
  static std::size_t index(std::uint64_t u) noexcept {
    constexpr std::uint64_t linear = std::uint64_t{1} << sub_bits;
    if (u < linear) return static_cast<std::size_t>(u);
    const int e = std::min(static_cast<int>(std::bit_width(u)) - 1, top_exponent - 1);  // u in [2^e, 2^(e+1))
    const std::uint64_t sub = std::min<std::uint64_t>((u >> (e - sub_bits)) - linear, linear - 1);
    return static_cast<std::size_t>(linear + static_cast<std::uint64_t>(e - sub_bits) * linear + sub);
  }
  static double middle(std::size_t i) noexcept {
    constexpr std::size_t linear = std::size_t{1} << sub_bits;
    if (i < linear) return static_cast<double>(i);
    const std::size_t range = (i - linear) / linear, sub = (i - linear) % linear;
    const double width = std::ldexp(1.0, static_cast<int>(range));
    return static_cast<double>(linear + sub) * width + (width - 1) / 2;
  }
  std::array<std::uint64_t, buckets> counts_{};
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

}  // namespace armada
