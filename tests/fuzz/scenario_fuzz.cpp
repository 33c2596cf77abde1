// libFuzzer target: the scenario parser on arbitrary text, then what `armada validate`
// builds from it (the simulator, not run). Findings: a crash or sanitizer report, an
// exception other than scenario_error, a refusal without FILE:LINE:COL, or a scenario the
// parser accepts and the simulator refuses (validate and simulate must refuse the same
// files, and every refusal must name the offending node).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "armada/error.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "scenario_fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

bool has_location(const std::string& msg) {
  // "fuzz.yaml:LINE:COL: ..."
  const std::string head = "fuzz.yaml:";
  if (msg.rfind(head, 0) != 0) return false;
  std::size_t i = head.size(), digits = 0;
  while (i < msg.size() && msg[i] >= '0' && msg[i] <= '9') ++i, ++digits;
  if (digits == 0 || i >= msg.size() || msg[i] != ':') return false;
  ++i;
  digits = 0;
  while (i < msg.size() && msg[i] >= '0' && msg[i] <= '9') ++i, ++digits;
  return digits > 0 && msg.compare(i, 2, ": ") == 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  armada::scenario sc;
  try {
    sc = armada::parse_scenario(text, "fuzz.yaml");
  } catch (const armada::scenario_error& e) {
    if (!has_location(e.what())) finding("refusal without FILE:LINE:COL", e.what());
    return 0;
  }
  try {
    const armada::simulator check(sc.sim);
  } catch (const armada::input_error& e) {
    finding("the parser accepted what the simulator refuses", e.what());
  }
  return 0;
}
