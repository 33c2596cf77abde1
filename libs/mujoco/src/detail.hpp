#pragma once
// Private helpers of armada_mujoco.
#include <spdlog/logger.h>

namespace armada::mujoco::detail {

/// The library's logger "armada.mujoco": the one registered by the application under that
/// name, else one sharing the default logger's sinks.
spdlog::logger& logger();

/// Routes MuJoCo's warnings to logger() and its errors to a logged abort (they are
/// internal invariants: out of memory, a corrupt model) instead of MuJoCo's default, which
/// writes MUJOCO_LOG.TXT into the working directory and exits. Idempotent, thread-safe.
void install_handlers();

}  // namespace armada::mujoco::detail
