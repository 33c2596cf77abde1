#include "armada/live/snapshot.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iterator>

namespace armada::live {

namespace {

void number(std::string& out, double v) {
  if (std::isfinite(v))
    fmt::format_to(std::back_inserter(out), "{}", v);
  else
    out += "null";
}

void vector(std::string& out, std::span<const double> v) {
  out += '[';
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ',';
    number(out, v[i]);
  }
  out += ']';
}

}  // namespace

std::string_view snapshot_json_schema() noexcept {
  return R"({
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "armada.live.Snapshot",
  "description": "One step of an armada run: the leader and every follower's end effector",
  "type": "object",
  "required": ["t", "leader", "followers"],
  "properties": {
    "t": {"type": "number", "description": "simulated time [s]"},
    "leader": {"type": "array", "items": {"type": ["number", "null"]}, "description": "the leader's position x_d [m]"},
    "followers": {
      "type": "array",
      "items": {
        "type": "object",
        "required": ["id", "x", "e_norm"],
        "properties": {
          "id": {"type": "integer", "minimum": 1, "description": "follower i"},
          "x": {"type": "array", "items": {"type": ["number", "null"]}, "description": "end-effector position x_i [m]"},
          "e_norm": {"type": ["number", "null"], "description": "tracking error |x_i - x_d| [m]"}
        }
      }
    }
  }
})";
}

void write_json(const snapshot& s, std::string& out) {
  out.clear();
  out += "{\"t\":";
  number(out, s.t);
  out += ",\"leader\":";
  vector(out, s.leader);
  out += ",\"followers\":[";
  for (std::size_t i = 0; i < s.followers.size(); ++i) {
    const follower_snapshot& f = s.followers[i];
    if (i) out += ',';
    fmt::format_to(std::back_inserter(out), "{{\"id\":{},\"x\":", f.id);
    vector(out, f.x);
    out += ",\"e_norm\":";
    number(out, f.e_norm);
    out += '}';
  }
  out += "]}";
}

}  // namespace armada::live
