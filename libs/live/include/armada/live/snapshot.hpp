#pragma once
/// The JSON channel the built-in live page reads: `armada/live`, schema `armada.live.Snapshot`
/// (encoding "json", schemaEncoding "jsonschema").
///
/// One message per published step (the server's rate limit decimates it like any channel):
///
///     {"t": 1.25,                                   simulated time [s]
///      "leader": [1.8, 0.4],                        the leader's position x_d [m], dim m
///      "followers": [                               in follower order
///        {"id": 1, "x": [1.79, 0.41], "e_norm": 0.0141},   end effector x_i [m], |x_i - x_d| [m]
///        ...]}
///
/// Numbers are written in the shortest form that reads back to the same double; a NaN or an
/// infinity (a diverged follower) is written as null. The log time of the message is t in ns.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace armada::live {

inline constexpr std::string_view snapshot_topic = "armada/live";
inline constexpr std::string_view snapshot_schema_name = "armada.live.Snapshot";

/// The JSON Schema (draft 2020-12) of a snapshot message.
[[nodiscard]] std::string_view snapshot_json_schema() noexcept;

/// One follower in a snapshot. `x` has the task-space dimension m (usually 2).
struct follower_snapshot {
  std::uint32_t id = 0;
  std::span<const double> x;
  double e_norm = 0;
};

/// One step: simulated time [s], the leader's x_d (dim m) and every follower.
struct snapshot {
  double t = 0;
  std::span<const double> leader;
  std::span<const follower_snapshot> followers;
};

/// Writes `s` as one JSON object into `out` (cleared first). Does not allocate once `out`
/// has grown to the message size.
void write_json(const snapshot& s, std::string& out);

}  // namespace armada::live
