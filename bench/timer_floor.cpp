// The wall-clock pacing floor of this host: one process that does nothing but wake up
// every period, as the realtime services do (absolute deadlines, 1 us timer slack).
// Prints the wake-up lateness that any paced service inherits from the host.
//   usage: armada_timer_floor [PERIOD_US] [SECONDS]
#include <sys/prctl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

int main(int argc, char** argv) {
  const long period_us = argc > 1 ? std::strtol(argv[1], nullptr, 10) : 1000;
  const double seconds = argc > 2 ? std::strtod(argv[2], nullptr) : 10.0;
  if (period_us <= 0 || !(seconds > 0)) {
    std::fprintf(stderr, "usage: armada_timer_floor [PERIOD_US > 0] [SECONDS > 0]\n");
    return 2;
  }
  prctl(PR_SET_TIMERSLACK, 1UL);
  using clock_type = std::chrono::steady_clock;
  const auto period = std::chrono::microseconds(period_us);
  const auto ticks = static_cast<long>(seconds * 1e6 / static_cast<double>(period_us));
  std::vector<double> late;
  late.reserve(static_cast<std::size_t>(ticks));
  const auto t0 = clock_type::now();
  for (long k = 1; k <= ticks; ++k) {
    const auto at = t0 + period * k;
    std::this_thread::sleep_until(at);
    late.push_back(std::chrono::duration<double, std::micro>(clock_type::now() - at).count());
  }
  std::sort(late.begin(), late.end());
  auto pct = [&](double p) { return late[static_cast<std::size_t>(p * static_cast<double>(late.size() - 1))]; };
  std::printf("ticks %zu p50_us %.1f p99_us %.1f max_us %.1f\n", late.size(), pct(0.5), pct(0.99), late.back());
  return 0;
}
