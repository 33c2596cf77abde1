#pragma once
// Isolation of DDS tests: each test runs on its own domain id, created with the
// loopback configuration, and in its own partition, so tests can run side by side
// (ctest -j, other suites on the same host).
#include "armada/dds/dds.hpp"

#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>

#include <chrono>
#include <string>

namespace armada::dds::test {

/// A domain id for the running test: 100 + (hash of the full test name) % 100.
[[nodiscard]] dds_domainid_t test_domain_id();

/// A partition name unique to the running test and process: "<suite>.<test>.<pid>".
[[nodiscard]] std::string unique_partition();

/// Fixture: a loopback domain, one participant and the test's partition.
class dds_test : public ::testing::Test {
protected:
  dds_test();

  domain domain_;
  participant participant_;
  std::string partition_;
};

/// Runs handlers of `io` until `done()` holds or `timeout` passes; returns `done()`.
template <class Pred>
bool run_until(boost::asio::io_context& io, Pred done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  io.restart();  // a previous call's work guard going away stopped it
  auto guard = boost::asio::make_work_guard(io);
  while (!done()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline)
      return false;
    io.run_one_for(deadline - now);
  }
  return true;
}

/// Milliseconds between two time points, for timing assertions and reports.
[[nodiscard]] inline double ms_between(std::chrono::steady_clock::time_point a,
                                       std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace armada::dds::test
