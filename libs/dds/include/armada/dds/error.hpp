#pragma once
/// DDS error reporting: one error category for `dds_return_t` codes, one exception
/// type, and one mapper `check()` used for every call into Cyclone's C API.
#include <dds/dds.h>

#include <string_view>
#include <system_error>

namespace armada::dds {

/// The category of Cyclone DDS return codes; `message(rc)` is `dds_strretcode(rc)`.
/// Its name is "dds".
[[nodiscard]] const std::error_category& dds_category() noexcept;

/// The `std::error_code` for a (negative) DDS return code.
[[nodiscard]] std::error_code make_error_code(dds_return_t rc) noexcept;

/// Thrown when a DDS call fails. `code().value()` is the DDS return code (< 0) and
/// `what()` reads "<what>: <dds_strretcode text>".
class error : public std::system_error {
public:
  error(dds_return_t rc, std::string_view what);
  /// The DDS return code (negative).
  [[nodiscard]] dds_return_t retcode() const noexcept { return code().value(); }
};

/// Throws `error(rc, what)`.
[[noreturn]] void throw_error(dds_return_t rc, std::string_view what);

/// Returns `rc` when it is >= 0 (a success code, a count or an entity handle) and
/// throws `armada::dds::error` otherwise. `what` names the failed operation.
inline dds_return_t check(dds_return_t rc, std::string_view what) {
  if (rc < 0) [[unlikely]]
    throw_error(rc, what);
  return rc;
}

}  // namespace armada::dds
