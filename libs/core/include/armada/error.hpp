#pragma once
/// Error conventions: bad user input throws armada::input_error naming the offending
/// field and value; a broken internal invariant terminates via ARMADA_INVARIANT.
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace armada {

/// Thrown for invalid user input (scenario values, graphs, command-line values).
class input_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] inline void invariant_failed(const char* expr, const char* file, int line) noexcept {
  std::fprintf(stderr, "armada: internal invariant violated: %s (%s:%d)\n", expr, file, line);
  std::abort();
}

}  // namespace armada

#define ARMADA_INVARIANT(expr) \
  ((expr) ? static_cast<void>(0) : ::armada::invariant_failed(#expr, __FILE__, __LINE__))
