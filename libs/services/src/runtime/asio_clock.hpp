#pragma once
/// The host's driver_clock: the steady and system clocks, and boost::asio steady_timers
/// on the host's executor.
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>

#include "runtime/clock.hpp"

namespace armada::svc {

class asio_clock final : public driver_clock {
public:
  explicit asio_clock(boost::asio::io_context& io) : io_(io) {}
  time_point now() const override { return std::chrono::steady_clock::now(); }
  std::chrono::system_clock::time_point wall_now() const override { return std::chrono::system_clock::now(); }
  std::unique_ptr<timer> make_timer() override { return std::make_unique<asio_timer>(io_); }

private:
  class asio_timer final : public timer {
  public:
    explicit asio_timer(boost::asio::io_context& io) : t_(io) {}
    void at(time_point t, std::function<void()> fn) override {
      t_.expires_at(t);  // (a wait before is aborted: its handler sees an error and does nothing)
      t_.async_wait([fn = std::move(fn)](const boost::system::error_code& ec) {
        if (!ec) fn();
      });
    }
    void cancel() override { t_.cancel(); }

  private:
    boost::asio::steady_timer t_;
  };
  boost::asio::io_context& io_;
};

}  // namespace armada::svc
