#include "armada/dds/error.hpp"

#include <string>

namespace armada::dds {
namespace {

class dds_error_category final : public std::error_category {
public:
  const char* name() const noexcept override { return "dds"; }
  std::string message(int ev) const override { return dds_strretcode(ev); }
};

}  // namespace

const std::error_category& dds_category() noexcept {
  static const dds_error_category category;
  return category;
}

std::error_code make_error_code(dds_return_t rc) noexcept { return {rc, dds_category()}; }

error::error(dds_return_t rc, std::string_view what)
    : std::system_error(make_error_code(rc), std::string(what)) {}

void throw_error(dds_return_t rc, std::string_view what) { throw error(rc, what); }

}  // namespace armada::dds
