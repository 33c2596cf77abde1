#include "detail.hpp"

#include <spdlog/spdlog.h>

namespace armada::dds::detail {

spdlog::logger& logger() {
  static const std::shared_ptr<spdlog::logger> instance = [] {
    if (auto registered = spdlog::get("armada.dds"))
      return registered;
    const auto& sinks = spdlog::default_logger()->sinks();
    return std::make_shared<spdlog::logger>("armada.dds", sinks.begin(), sinks.end());
  }();
  return *instance;
}

}  // namespace armada::dds::detail
