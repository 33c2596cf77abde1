#pragma once
/// The drivers' time, as an interface: now (steady and wall), and timers that call a
/// function at a time point (what the drivers used boost::asio::steady_timer for). The
/// host's is asio_clock (on its executor, runtime/asio_clock.hpp); the driver tests' is a
/// fake one, whose time only moves when the test says (tests/services/test_drivers.cpp).
#include <chrono>
#include <functional>
#include <memory>

namespace armada::svc {

class driver_clock {
public:
  using time_point = std::chrono::steady_clock::time_point;
  virtual ~driver_clock() = default;

  virtual time_point now() const = 0;
  /// The wall clock (a realtime run's start is a wall time, announced by the leader).
  virtual std::chrono::system_clock::time_point wall_now() const = 0;

  /// One timer: at(t, fn) calls fn at t (never from inside at(), even if t is past),
  /// instead of what it waited for before; cancel() (or its destruction) forgets it.
  class timer {
  public:
    virtual ~timer() = default;
    virtual void at(time_point t, std::function<void()> fn) = 0;
    virtual void cancel() = 0;
  };
  virtual std::unique_ptr<timer> make_timer() = 0;
};

}  // namespace armada::svc
